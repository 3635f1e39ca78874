// graspsim's report page (docs/report.md): the run's scene, clouds, grasp pairs and trials in 3D
// (three.js), the trials' table, a phase switch and a timeline. All data is in the page.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const D = JSON.parse(document.getElementById('graspsim-data').textContent);
const TRIALS_DOC = JSON.parse(document.getElementById('graspsim-trials').textContent);
const TRIALS = TRIALS_DOC && Array.isArray(TRIALS_DOC.trials) ? TRIALS_DOC.trials : [];
const U = D.unit_m;

// colours: the pictures' (sim/scene_render.h, pipeline/report.cc) and one per outcome
const OUTCOME_COLOURS = {
  held: '#2e9e4f', slipped: '#e0a526', lost: '#d23c3c', no_contact: '#8a8f98',
  collision: '#8e44ad', unreachable: '#4a78c2', unstable: '#d0359b', pushed: '#a0522d', error: '#333333',
};
const srgb = (r, g, b) => new THREE.Color().setRGB(r, g, b, THREE.SRGBColorSpace);  // colours as sRGB, like the pictures'
const C = {
  background: srgb(0.12, 0.13, 0.16), sensor: srgb(0.2, 0.4, 0.95),
  model: srgb(0.55, 0.55, 0.55), view: srgb(0.9, 0.1, 0.1), aligned: srgb(0.1, 0.75, 0.2),
  thumb: srgb(0.9, 0.05, 0.05), finger: srgb(0.15, 0.35, 0.95), arrow: srgb(0.92, 0.92, 0.92),
  contact: srgb(1.0, 0.92, 0.2), force: srgb(0.2, 0.95, 0.95), object: srgb(0.85, 0.55, 0.15),
};
const rgb = (a) => srgb(a[0], a[1], a[2]);
const css = (c) => '#' + c.getHexString();

// ---- poses and kinematics --------------------------------------------------------------------
function poseMatrix(P) {  // PoseToJson: 4x4 row-major nested arrays
  const m = new THREE.Matrix4();
  m.set(P[0][0], P[0][1], P[0][2], P[0][3], P[1][0], P[1][1], P[1][2], P[1][3],
    P[2][0], P[2][1], P[2][2], P[2][3], P[3][0], P[3][1], P[3][2], P[3][3]);
  return m;
}
function originMatrix(o) {  // URDF <origin xyz rpy>: R = Rz(yaw) Ry(pitch) Rx(roll)
  const m = new THREE.Matrix4().makeRotationFromEuler(new THREE.Euler(o.rpy[0], o.rpy[1], o.rpy[2], 'ZYX'));
  m.setPosition(o.xyz[0], o.xyz[1], o.xyz[2]);
  return m;
}
function poseFromSample(s, k) {  // x, y, z, qw, qx, qy, qz at s[k..k+6]
  const q = new THREE.Quaternion(s[k + 4], s[k + 5], s[k + 6], s[k + 3]).normalize();
  return new THREE.Matrix4().compose(new THREE.Vector3(s[k], s[k + 1], s[k + 2]), q, new THREE.Vector3(1, 1, 1));
}

const HAND = D.hand;
const LINK_INDEX = new Map(HAND.links.map((l, i) => [l.name, i]));
const JOINT_ORIGINS = HAND.joints.map((j) => originMatrix(j.origin));
// link poses in W: the root (palm, frame H) at X_WH, each joint's child at parent * origin * motion(q);
// a mimic joint follows its leader (q = multiplier * q_leader + offset), as sim/urdf_model.h does
function linkPoses(X_WH, joints) {
  const X = new Array(HAND.links.length);
  X[LINK_INDEX.get(HAND.root)] = X_WH.clone();
  const value = (j) => {
    if (j.mimic) return j.mimic.multiplier * (joints[j.mimic.joint] ?? 0) + j.mimic.offset;
    return joints[j.name] ?? 0;
  };
  HAND.joints.forEach((j, k) => {
    const parent = X[LINK_INDEX.get(j.parent)];
    if (!parent) return;
    const m = parent.clone().multiply(JOINT_ORIGINS[k]);
    const q = j.type === 'fixed' ? 0 : value(j);
    const axis = new THREE.Vector3(j.axis[0], j.axis[1], j.axis[2]).normalize();
    if (j.type === 'revolute' || j.type === 'continuous') m.multiply(new THREE.Matrix4().makeRotationAxis(axis, q));
    else if (j.type === 'prismatic') m.multiply(new THREE.Matrix4().makeTranslation(axis.x * q, axis.y * q, axis.z * q));
    X[LINK_INDEX.get(j.child)] = m;
  });
  return X;
}

// ---- geometry ---------------------------------------------------------------------------------
function meshGeometry(m) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(Float32Array.from(m.v, (x) => x * U), 3));
  g.setIndex(m.f);
  g.computeVertexNormals();
  g.computeBoundingSphere();
  return g;
}
function cloudPoints(cloud, colour, size, label) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(Float32Array.from(cloud.p, (x) => x * U), 3));
  g.computeBoundingSphere();
  const pts = new THREE.Points(g, new THREE.PointsMaterial({ color: colour, size, sizeAttenuation: false }));
  pts.userData.label = label;
  return pts;
}
function standard(colour, extra = {}) {
  return new THREE.MeshStandardMaterial(Object.assign({ color: colour, roughness: 0.6, metalness: 0.05 }, extra));
}
function placed(object, X) {
  object.matrixAutoUpdate = false;
  object.matrix.copy(X);
  return object;
}
function arrow(from, to, colour, radius, label) {  // a shaft and a cone, from -> to
  const dir = new THREE.Vector3().subVectors(to, from);
  const len = dir.length();
  const group = new THREE.Group();
  if (len < 1e-9) return group;
  const head = Math.min(0.4 * len, 6 * radius);
  const mat = new THREE.MeshBasicMaterial({ color: colour });
  const shaft = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, len - head, 8), mat);
  shaft.position.y = (len - head) / 2;
  const cone = new THREE.Mesh(new THREE.ConeGeometry(2.5 * radius, head, 12), mat);
  cone.position.y = len - head / 2;
  group.add(shaft, cone);
  group.position.copy(from);
  group.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), dir.normalize());
  group.userData.label = label;
  return group;
}
function textSprite(text, colour, height) {
  const canvas = document.createElement('canvas');
  const ctx = canvas.getContext('2d');
  ctx.font = 'bold 40px sans-serif';
  const w = Math.ceil(ctx.measureText(text).width) + 16;
  canvas.width = w;
  canvas.height = 52;
  ctx.fillStyle = 'rgba(20,21,26,0.75)';
  ctx.fillRect(0, 0, w, 52);
  ctx.font = 'bold 40px sans-serif';
  ctx.fillStyle = colour;
  ctx.textBaseline = 'middle';
  ctx.fillText(text, 8, 27);
  const tex = new THREE.CanvasTexture(canvas);
  tex.colorSpace = THREE.SRGBColorSpace;
  const s = new THREE.Sprite(new THREE.SpriteMaterial({ map: tex, depthTest: false }));
  s.scale.set(height * w / 52, height, 1);
  s.renderOrder = 10;
  return s;
}

// ---- the view ---------------------------------------------------------------------------------
const box = document.getElementById('canvas-box');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
box.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = C.background;
const camera = new THREE.PerspectiveCamera(40, 1, 0.005, 50);
camera.up.set(0, 0, 1);
scene.add(camera);
scene.add(new THREE.HemisphereLight(0xffffff, 0x444455, 1.6));
const headlight = new THREE.DirectionalLight(0xffffff, 1.8);
headlight.position.set(0.3, 0.6, 1);
camera.add(headlight);
const controls = new OrbitControls(camera, renderer.domElement);

const layers = {};
function layer(key, label, on) {
  const g = new THREE.Group();
  g.visible = on;
  scene.add(g);
  layers[key] = { group: g, label };
  return g;
}
const sceneLayer = layer('scene', 'scene', true);
const modelLayer = layer('model', 'model cloud (true pose)', false);
const viewLayer = layer('view', 'partial view', false);
const alignedLayer = layer('aligned', 'aligned model', false);
const graspLayer = layer('grasps', 'grasp pairs', true);
const trialLayer = layer('trial', 'trial: hand, contacts', true);

const X_WO_true = poseMatrix(D.X_WO_true);
const X_WS = poseMatrix(D.X_WS);
let staticTarget = null;
D.scene_meshes.forEach((m) => {
  const mesh = placed(new THREE.Mesh(meshGeometry(m), standard(rgb(m.rgb), { flatShading: true, side: THREE.DoubleSide })),
    poseMatrix(m.X_W));
  mesh.userData.label = (m.kind === 'target' ? 'target' : m.kind) + " '" + m.name + "'";
  if (m.kind === 'target') staticTarget = mesh;
  sceneLayer.add(mesh);
});
const sensorPos = new THREE.Vector3().setFromMatrixPosition(X_WS);
{
  const s = new THREE.Mesh(new THREE.SphereGeometry(0.03, 20, 14), standard(C.sensor));
  s.position.copy(sensorPos);
  s.userData.label = 'work sensor S';
  sceneLayer.add(s);
  const axis = new THREE.Vector3(0, 0, 0.25).applyMatrix4(X_WS);
  sceneLayer.add(arrow(sensorPos, axis, C.sensor, 0.006, 'work sensor S: view axis'));
}
if (D.model_O) modelLayer.add(placed(cloudPoints(D.model_O, C.model, 2, 'model cloud (frame O, drawn at the true pose)'), X_WO_true));
if (D.view_S) viewLayer.add(placed(cloudPoints(D.view_S, C.view, 3, 'partial view (sensor frame S, drawn in W)'), X_WS));
if (D.model_O && D.X_WO_estimated)
  alignedLayer.add(placed(cloudPoints(D.model_O, C.aligned, 2, 'aligned model (estimated pose)'), poseMatrix(D.X_WO_estimated)));

const TARGET_MESH = D.scene_meshes[D.target_index];  // frame O
const targetGeometry = meshGeometry(TARGET_MESH);
targetGeometry.computeBoundingBox();
const diameter = targetGeometry.boundingBox.min.distanceTo(targetGeometry.boundingBox.max);
D.grasps_W.forEach((g) => {
  const r = (g.index === 0 ? 0.05 : 0.03) * diameter;
  for (const [p, n, colour, what] of [[g.p, g.normal_p, C.thumb, 'thumb point'], [g.t, g.normal_t, C.finger, 'finger point']]) {
    const P = new THREE.Vector3(...p), N = new THREE.Vector3(...n);
    const s = new THREE.Mesh(new THREE.SphereGeometry(r, 16, 12), standard(colour));
    s.position.copy(P);
    s.userData.label = 'grasp pair ' + g.index + ': ' + what + ' (width ' + (g.width_m * 1000).toFixed(1) + ' mm, angle ' +
      g.angle_rad.toFixed(4) + ' rad)';
    graspLayer.add(s);
    graspLayer.add(arrow(P.clone().addScaledVector(N, 0.05), P.clone().addScaledVector(N, 0.006), C.arrow, 0.0012,
      'grasp pair ' + g.index + ': force direction at the ' + what));
    const label = textSprite(String(g.index), '#ffffff', 0.012);
    label.position.copy(P.clone().addScaledVector(N, 0.056));
    label.userData.label = 'grasp pair ' + g.index;
    graspLayer.add(label);
  }
});

// the hand: a group per link, its URDF visuals (collisions when it has none)
const handRoot = new THREE.Group();
trialLayer.add(handRoot);
const handMaterial = standard(srgb(0.75, 0.77, 0.8));
const materialsByColour = new Map();
const linkGroups = HAND.links.map((l) => {
  const group = new THREE.Group();
  group.matrixAutoUpdate = false;
  const shapes = l.visuals.length ? l.visuals : l.collisions;
  for (const v of shapes) {
    let geom = null;
    if (v.type === 'box') geom = new THREE.BoxGeometry(v.size[0], v.size[1], v.size[2]);
    else if (v.type === 'cylinder') geom = new THREE.CylinderGeometry(v.radius, v.radius, v.length, 24).rotateX(Math.PI / 2);
    else if (v.type === 'sphere') geom = new THREE.SphereGeometry(v.radius, 18, 12);
    else if (v.type === 'mesh' && v.mesh) geom = meshGeometry(v.mesh);
    if (!geom) continue;
    let mat = handMaterial;
    if (v.rgb) {
      const key = v.rgb.join(',');
      if (!materialsByColour.has(key)) materialsByColour.set(key, standard(rgb(v.rgb)));
      mat = materialsByColour.get(key);
    }
    const mesh = new THREE.Mesh(geom, mat);
    mesh.matrixAutoUpdate = false;
    mesh.matrix.copy(originMatrix(v.origin));
    mesh.userData.label = "hand link '" + l.name + "'" + (v.material ? ' (' + v.material + ')' : '');
    group.add(mesh);
  }
  handRoot.add(group);
  return group;
});
const trialObject = new THREE.Mesh(targetGeometry, standard(C.object, { flatShading: true }));
trialObject.matrixAutoUpdate = false;
trialLayer.add(trialObject);
const contactGroup = new THREE.Group();
trialLayer.add(contactGroup);

// the target's surface normal nearest to a point of O (the contact force's line: normal forces push
// into the surface)
const TRI_NORMALS = [], TRI_CENTRES = [];
{
  const v = TARGET_MESH.v, f = TARGET_MESH.f;
  const P = (i) => new THREE.Vector3(v[3 * i] * U, v[3 * i + 1] * U, v[3 * i + 2] * U);
  const tri = new THREE.Triangle();
  for (let k = 0; k < f.length; k += 3) {
    tri.set(P(f[k]), P(f[k + 1]), P(f[k + 2]));
    TRI_NORMALS.push(tri.getNormal(new THREE.Vector3()));
    TRI_CENTRES.push(tri.clone());
  }
}
function surfaceNormalO(p_O) {
  let best = Infinity, n = null;
  const q = new THREE.Vector3();
  TRI_CENTRES.forEach((t, k) => {
    t.closestPointToPoint(p_O, q);
    const d = q.distanceToSquared(p_O);
    if (d < best) { best = d; n = TRI_NORMALS[k]; }
  });
  return n;
}

// ---- state of the page --------------------------------------------------------------------------
const state = { trial: -1, phase: 'closed', sample: -1, source: null, playing: false };
function trialStates(i) {  // trials.json's states, else the states of the trial's snapshots
  const t = TRIALS[i];
  if (t && t.states && (t.states.closed || t.states.disturbed || t.states.struck)) return { states: t.states, source: 'trials.json states' };
  const s = D.snapshot_states.find((x) => x.index === (t ? t.index : i));
  if (s && (s.closed || s.disturbed || s.struck)) return { states: s, source: 'trial snapshots' };
  return { states: null, source: null };
}
function timelineOf(i) {
  const t = TRIALS[i];
  return t && t.timeline && Array.isArray(t.timeline.samples) && t.timeline.samples.length ? t.timeline : null;
}
function outcomeColour(i) { return new THREE.Color(OUTCOME_COLOURS[TRIALS[i].outcome] || '#999999'); }

function showHand(X_WH, joints, colour) {
  const X = linkPoses(X_WH, joints);
  linkGroups.forEach((g, k) => {
    g.visible = !!X[k];
    if (X[k]) g.matrix.copy(X[k]);
    g.matrixWorldNeedsUpdate = true;
  });
  handMaterial.color.copy(colour).lerp(srgb(0.75, 0.77, 0.8), 0.35);
  handRoot.visible = true;
}
function clearContacts() {
  for (const c of [...contactGroup.children]) {
    contactGroup.remove(c);
    c.traverse((o) => { if (o.geometry) o.geometry.dispose(); });
  }
}
function showContacts(st, X_WO) {
  clearContacts();
  if (!st.contacts) return;
  const X_OW = X_WO.clone().invert();
  const R_WO = new THREE.Matrix3().setFromMatrix4(X_WO);
  for (const c of st.contacts) {
    const p = new THREE.Vector3(...c.p_W);
    const who = c.link ? "hand link '" + c.link + "'" : c.body;
    const s = new THREE.Mesh(new THREE.SphereGeometry(0.0025, 10, 8), new THREE.MeshBasicMaterial({ color: C.contact }));
    s.position.copy(p);
    s.userData.label = 'contact with ' + who + ': ' + c.normal_force_n.toFixed(2) + ' N';
    contactGroup.add(s);
    // the force's line: trials.json's n_W (into the object) when recorded, else the object's surface
    // normal nearest the point (a normal force pushes into the surface)
    let into = null;
    if (Array.isArray(c.n_W)) into = new THREE.Vector3(...c.n_W).normalize();
    else {
      const n_O = surfaceNormalO(p.clone().applyMatrix4(X_OW));
      if (n_O) into = n_O.clone().applyMatrix3(R_WO).normalize().negate();
    }
    if (into && c.normal_force_n > 0) {
      const len = Math.min(0.08, Math.max(0.006, 0.004 * c.normal_force_n));
      contactGroup.add(arrow(p.clone().addScaledVector(into, -len), p, C.force, 0.0009,
        'contact force on the object from ' + who + ': ' + c.normal_force_n.toFixed(2) + ' N'));
    }
  }
}

function applyState(st, i) {
  const X_WO = poseMatrix(st.X_WO);
  trialObject.matrix.copy(X_WO);
  trialObject.matrixWorldNeedsUpdate = true;
  trialObject.visible = true;
  trialObject.userData.label = "target '" + D.part + "' in trial " + TRIALS[i].index + ' (' + state.phase + ', t ' +
    st.t_s.toFixed(3) + ' s)';
  if (staticTarget) staticTarget.visible = false;
  showHand(poseMatrix(st.X_WH), st.joints || {}, outcomeColour(i));
  showContacts(st, X_WO);
}
function applySample(i, k) {
  const tl = timelineOf(i);
  const s = tl.samples[k];
  const joints = {};
  tl.joint_names.forEach((name, j) => { joints[name] = s[15 + j]; });
  const X_WO = poseFromSample(s, 1);
  trialObject.matrix.copy(X_WO);
  trialObject.matrixWorldNeedsUpdate = true;
  trialObject.visible = true;
  const phase = tl.phases[s[s.length - 1]] ?? '?';  // the phase index is each sample's last number
  trialObject.userData.label = "target '" + D.part + "' in trial " + TRIALS[i].index + ' (' + phase + ', t ' + s[0].toFixed(3) + ' s)';
  if (staticTarget) staticTarget.visible = false;
  showHand(poseFromSample(s, 8), joints, outcomeColour(i));
  clearContacts();
  document.getElementById('timeline-label').textContent = 't ' + s[0].toFixed(3) + ' s, ' + phase;
}
function hideTrial() {
  handRoot.visible = false;
  trialObject.visible = false;
  clearContacts();
  if (staticTarget) staticTarget.visible = true;
}

function showTrial(i, phase) {
  if (phase) state.phase = phase;
  state.trial = i;
  state.sample = -1;
  stop();
  document.querySelectorAll('#trials tbody tr').forEach((tr) => tr.classList.toggle('selected', Number(tr.dataset.trial) === i));
  document.getElementById('shown-trial').textContent = i >= 0 ? '#' + TRIALS[i].index + ' ' + TRIALS[i].outcome : '\u2013';
  const { states, source } = i >= 0 ? trialStates(i) : { states: null, source: null };
  state.source = source;
  // a pushed trial has only the state where the hand struck the object
  if (states && !states[state.phase] && states.struck) state.phase = 'struck';
  else if (states && !states[state.phase] && state.phase === 'struck') state.phase = 'closed';
  const st = states ? states[state.phase] : null;
  if (st) applyState(st, i);
  else hideTrial();
  document.querySelectorAll('input[name=phase]').forEach((r) => {
    r.checked = r.value === state.phase;
    r.disabled = !(states && states[r.value]);
  });
  const tl = i >= 0 ? timelineOf(i) : null;
  document.getElementById('timeline-box').hidden = !tl;
  document.getElementById('no-timeline').hidden = !!tl || i < 0;
  if (tl) {
    const slider = document.getElementById('timeline');
    slider.max = String(tl.samples.length - 1);
    let k = 0;  // the sample nearest the shown state's time
    if (st) tl.samples.forEach((s, j) => { if (Math.abs(s[0] - st.t_s) < Math.abs(tl.samples[k][0] - st.t_s)) k = j; });
    slider.value = String(k);
    document.getElementById('timeline-label').textContent = 't ' + tl.samples[k][0].toFixed(3) + ' s';
  }
  detail(i, st, source);
  drawPlots(i);
  render();
}
function showSample(k) {
  if (state.trial < 0 || !timelineOf(state.trial)) return;
  state.sample = k;
  document.getElementById('timeline').value = String(k);
  applySample(state.trial, k);
  render();
}

// the timeline's play: the recorded samples at their own pace (dt_s per sample)
let playTimer = null;
function stop() {
  if (playTimer) clearInterval(playTimer);
  playTimer = null;
  state.playing = false;
  document.getElementById('play').textContent = '\u25b6 play';
}
function play() {
  const tl = timelineOf(state.trial);
  if (!tl) return;
  if (state.playing) { stop(); return; }
  state.playing = true;
  document.getElementById('play').textContent = '\u23f8 pause';
  let k = Number(document.getElementById('timeline').value);
  if (k >= tl.samples.length - 1) k = 0;
  const stride = Math.max(1, Math.round(0.033 / (tl.dt_s || 0.01)));
  playTimer = setInterval(() => {
    showSample(k);
    k += stride;
    if (k >= tl.samples.length) { showSample(tl.samples.length - 1); stop(); }
  }, 33);
}

// ---- table, details, legend, layers ---------------------------------------------------------------
const fmt = (v, d) => (typeof v === 'number' && isFinite(v) ? v.toFixed(d) : '\u2013');
const robust = TRIALS.some((t) => t.robustness && typeof t.robustness === 'object');
function buildTable() {
  const head = ['#', 'outcome', 'width_mm', 'grasp', 'angle_rad', 'slip_mm', 'slip_deg', 'min_force_N']
    .concat(robust ? ['robust'] : []).concat(['phase']);
  // data goes in as text, never as markup: a name or an outcome that holds '<img onerror=…>' stays text
  const cell = (tag, text) => { const c = document.createElement(tag); c.textContent = String(text); return c; };
  const headRow = document.createElement('tr');
  head.forEach((h) => headRow.appendChild(cell('th', h)));
  document.querySelector('#trials thead').replaceChildren(headRow);
  const body = document.querySelector('#trials tbody');
  if (!TRIALS.length) {
    const tr = document.createElement('tr');
    const td = cell('td', 'no trials (verdict ' + D.info.verdict + ')');
    td.colSpan = head.length;
    td.style.textAlign = 'left';
    tr.appendChild(td);
    body.replaceChildren(tr);
    return;
  }
  TRIALS.forEach((t, i) => {
    const tr = document.createElement('tr');
    tr.dataset.trial = String(i);
    const slipM = Math.max(t.max_slip_m, t.max_slip_from_close_m), slipR = Math.max(t.max_slip_rad, t.max_slip_from_close_rad);
    const cells = [t.index, t.outcome,
      fmt(t.grasp.width_m * 1000, 1), t.grasp_type, fmt(t.grasp.angle_rad, 4), fmt(slipM * 1000, 2), fmt(slipR * 180 / Math.PI, 2),
      fmt(t.min_normal_force_n, 2)].concat(robust ? [t.robustness ? fmt(t.robustness.fraction, 2) : '\u2013'] : [])
      .concat([t.failed_phase || '-']);
    cells.forEach((c, k) => {
      const td = cell('td', c);
      if (k === 1) {
        td.className = 'outcome';
        const swatch = document.createElement('span');
        swatch.style.background = OUTCOME_COLOURS[t.outcome] || '#999';
        td.prepend(swatch);
      }
      tr.appendChild(td);
    });
    tr.addEventListener('click', () => showTrial(i));
    body.appendChild(tr);
  });
}
// an element with text (never markup: the page sets no innerHTML from data)
function elem(tag, text, cls) {
  const e = document.createElement(tag);
  if (text !== undefined) e.textContent = String(text);
  if (cls) e.className = cls;
  return e;
}
function detail(i, st, source) {
  const box = document.getElementById('trial-detail');
  box.replaceChildren();
  if (i < 0) return;
  const t = TRIALS[i];
  const rows = [['trial', '#' + t.index + ' (' + t.grasp_type + ')'], ['outcome', t.outcome + (t.failed_phase ? ' in ' + t.failed_phase : '')],
    ['detail', t.detail || '\u2013'],
    ['shown', st ? ({ closed: 'end of close', disturbed: 'after disturbance', struck: 'struck on the approach' }[state.phase]) + ', t ' + st.t_s.toFixed(3) + ' s (' + source + ')'
      : 'no ' + state.phase + ' state recorded'],
    ['contacts', st && st.contacts ? String(st.contacts.length) + ' points, ' +
      st.contacts.reduce((a, c) => a + c.normal_force_n, 0).toFixed(2) + ' N in all' : '\u2013'],
    ['finger forces', Object.entries(t.finger_forces_n || {}).map(([k, v]) => k + ' ' + fmt(v, 2)).join(', ') || '\u2013']];
  const table = elem('table');
  for (const [k, v] of rows) {
    const tr = elem('tr');
    tr.append(elem('td', k), elem('td', v));
    table.appendChild(tr);
  }
  box.appendChild(table);
}
function buildLegend() {
  const entries = [[rgb(D.scene_meshes[D.target_index].rgb), "target '" + D.part + "'"]];
  if (D.scene_meshes.some((m) => m.kind === 'object')) entries.push([rgb(D.scene_meshes.find((m) => m.kind === 'object').rgb), 'other objects']);
  if (D.scene_meshes.some((m) => m.kind === 'obstacle')) entries.push([rgb(D.scene_meshes.find((m) => m.kind === 'obstacle').rgb), 'obstacles']);
  entries.push([C.sensor, 'work sensor, arrow: view axis'], [C.model, 'model cloud'], [C.view, 'partial view'],
    [C.aligned, 'aligned model'], [C.thumb, 'thumb point'], [C.finger, 'finger point'], [C.arrow, 'force direction (pair)'],
    [C.object, 'object in the trial'], [C.contact, 'contact point'], [C.force, 'contact normal force']);
  for (const [k, v] of Object.entries(OUTCOME_COLOURS)) entries.push([new THREE.Color(v), 'hand: ' + k]);
  for (const m of materialsByColour.keys()) {
    const l = HAND.links.flatMap((x) => x.visuals).find((v) => v.rgb && v.rgb.join(',') === m);
    entries.push([materialsByColour.get(m).color, 'hand ' + (l && l.material ? l.material : 'material')]);
  }
  const legend = document.getElementById('legend');
  legend.replaceChildren();
  for (const [c, t] of entries) {
    const item = elem('span'), swatch = elem('span', undefined, 'sw');
    swatch.style.background = css(c);
    item.append(swatch, t);
    legend.appendChild(item);
  }
}
function buildLayers() {
  const host = document.getElementById('layers');
  for (const [key, l] of Object.entries(layers)) {
    const lab = elem('label'), box = elem('input');
    box.type = 'checkbox';
    box.dataset.layer = key;
    box.checked = l.group.visible;
    box.addEventListener('change', (e) => { l.group.visible = e.target.checked; render(); });
    lab.append(box, ' ' + l.label);
    host.appendChild(lab);
  }
}

// ---- plots of the shown trial against time ------------------------------------------------------
// From its timeline: each digit's normal force, the object's slip in the palm (distance and angle,
// from the end of close and from the end of settle, the tolerance drawn) and the palm's acceleration
// (second differences of its position), over bands of the phases.
const PHASE_BANDS = { approach: '#eef1f6', close: '#fdf3e1', settle: '#e9f5ec', disturb: '#f8e8ea' };
const DIGIT_COLOURS = ['#c03ca8', '#2e9e4f', '#1f6fd1', '#d17a1f', '#7a4fc7', '#0f9b9b', '#8a8a2a'];
const plotInfo = [];
function relPose(s) {  // the object in the palm frame: X_HO = X_WH^-1 X_WO
  return new THREE.Matrix4().copy(poseFromSample(s, 8)).invert().multiply(poseFromSample(s, 1));
}
function poseGap(A, B) {  // [distance m, angle rad] between two poses
  const pa = new THREE.Vector3(), pb = new THREE.Vector3(), qa = new THREE.Quaternion(), qb = new THREE.Quaternion();
  const sc = new THREE.Vector3();
  A.decompose(pa, qa, sc);
  B.decompose(pb, qb, sc);
  return [pa.distanceTo(pb), qa.angleTo(qb)];
}
function plotSeries(tl) {
  const S = tl.samples, nq = tl.joint_names.length, digits = tl.digit_names || [];
  const t = S.map((s) => s[0]);
  const phase = S.map((s) => tl.phases[s[s.length - 1]]);
  const forces = digits.map((name, d) => ({ name, colour: DIGIT_COLOURS[d % DIGIT_COLOURS.length],
    y: S.map((s) => s[15 + nq + d]) }));
  // the references: the first sample of settle (end of close) and of disturb (end of settle)
  const ref = (p) => { const k = phase.indexOf(p); return k >= 0 ? relPose(S[k]) : null; };
  const fromClose = ref('settle'), fromSettle = ref('disturb');
  const slip = (R, j) => S.map((s, k) => (R && (phase[k] === 'settle' || phase[k] === 'disturb') ? poseGap(R, relPose(s))[j] : NaN));
  const slipCloseMm = slip(fromClose, 0).map((v) => 1000 * v), slipSettleMm = slip(fromSettle, 0).map((v) => 1000 * v);
  const slipCloseDeg = slip(fromClose, 1).map((v) => v * 180 / Math.PI), slipSettleDeg = slip(fromSettle, 1).map((v) => v * 180 / Math.PI);
  const acc = S.map((s, k) => {
    if (k === 0 || k + 1 >= S.length) return NaN;
    const h0 = t[k] - t[k - 1], h1 = t[k + 1] - t[k];
    if (!(h0 > 0 && h1 > 0)) return NaN;
    let a2 = 0;
    for (let c = 8; c < 11; ++c) {
      const a = 2 * ((S[k + 1][c] - s[c]) / h1 - (s[c] - S[k - 1][c]) / h0) / (h0 + h1);
      a2 += a * a;
    }
    return Math.sqrt(a2);
  });
  return { t, phase, forces, slipCloseMm, slipSettleMm, slipCloseDeg, slipSettleDeg, acc };
}
function drawPlot(canvas, spec) {
  const dpr = window.devicePixelRatio || 1;
  const W = canvas.clientWidth || 520, H = canvas.clientHeight || 120;
  canvas.width = Math.round(W * dpr);
  canvas.height = Math.round(H * dpr);
  const g = canvas.getContext('2d');
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, W, H);
  g.fillStyle = '#ffffff';
  g.fillRect(0, 0, W, H);
  const L = 46, R = 8, T = 16, B = 18;
  const t0 = spec.t[0], t1 = spec.t[spec.t.length - 1] || 1;
  let ymax = spec.floor || 0;
  for (const se of spec.series) for (const v of se.y) if (Number.isFinite(v)) ymax = Math.max(ymax, v);
  for (const h of spec.hlines || []) ymax = Math.max(ymax, h.y);
  ymax = ymax > 0 ? ymax * 1.08 : 1;
  const X = (x) => L + (W - L - R) * (x - t0) / Math.max(1e-9, t1 - t0);
  const Y = (y) => H - B - (H - T - B) * y / ymax;
  // the phase bands
  for (let k = 0; k < spec.t.length; ++k) {
    const x0 = X(spec.t[k]), x1 = X(k + 1 < spec.t.length ? spec.t[k + 1] : t1);
    g.fillStyle = PHASE_BANDS[spec.phase[k]] || '#f4f4f4';
    g.fillRect(x0, T, Math.max(1, x1 - x0), H - T - B);
  }
  // the axes, their ticks and titles
  g.strokeStyle = '#333';
  g.lineWidth = 1;
  g.beginPath();
  g.moveTo(L, T);
  g.lineTo(L, H - B);
  g.lineTo(W - R, H - B);
  g.stroke();
  g.fillStyle = '#333';
  g.font = '10px sans-serif';
  g.textAlign = 'right';
  g.textBaseline = 'middle';
  for (const y of [0, ymax / 2, ymax]) g.fillText(y.toPrecision(2), L - 4, Y(y));
  g.textAlign = 'center';
  g.textBaseline = 'top';
  for (const x of [t0, (t0 + t1) / 2, t1]) g.fillText(x.toFixed(2), X(x), H - B + 3);
  g.textAlign = 'left';
  g.fillText(spec.title + ' \u2014 time, s', L + 4, 2);
  // tolerances
  for (const h of spec.hlines || []) {
    g.strokeStyle = '#b00020';
    g.setLineDash([5, 3]);
    g.beginPath();
    g.moveTo(L, Y(h.y));
    g.lineTo(W - R, Y(h.y));
    g.stroke();
    g.setLineDash([]);
    g.fillStyle = '#b00020';
    g.textAlign = 'right';
    g.fillText(h.label, W - R - 2, Math.max(T, Y(h.y) - 12));
  }
  // the series, and their names
  let lx = L + 180;
  for (const se of spec.series) {
    g.strokeStyle = se.colour;
    g.lineWidth = 1.5;
    g.setLineDash(se.dash || []);
    g.beginPath();
    let pen = false;
    se.y.forEach((v, k) => {
      if (!Number.isFinite(v)) { pen = false; return; }
      if (pen) g.lineTo(X(spec.t[k]), Y(v)); else g.moveTo(X(spec.t[k]), Y(v));
      pen = true;
    });
    g.stroke();
    g.setLineDash([]);
    g.fillStyle = se.colour;
    g.textAlign = 'left';
    g.fillText(se.name, lx, 2);
    lx += g.measureText(se.name).width + 10;
  }
  return { title: spec.title, series: spec.series.length, y_max: ymax, t: [t0, t1], axes: true };
}
function drawPlots(i) {
  const tl = i >= 0 ? timelineOf(i) : null;
  const box = document.getElementById('plots');
  plotInfo.length = 0;
  box.hidden = !tl;
  if (!tl) return;
  const P = plotSeries(tl);
  const params = (TRIALS_DOC && TRIALS_DOC.params) || {};
  const tolMm = 1000 * (params.translation_tol_m || 0.01), tolDeg = (params.rotation_tol_rad || 0.1745) * 180 / Math.PI;
  const base = { t: P.t, phase: P.phase };
  plotInfo.push(drawPlot(document.getElementById('plot-forces'), { ...base, title: 'normal force, N',
    series: P.forces }));
  plotInfo.push(drawPlot(document.getElementById('plot-slip-mm'), { ...base, title: 'slip, mm', floor: 0.2 * tolMm,
    series: [{ name: 'from close', colour: '#1f6fd1', y: P.slipCloseMm },
      { name: 'from settle', colour: '#d17a1f', y: P.slipSettleMm, dash: [4, 3] }],
    hlines: [{ y: tolMm, label: 'tolerance ' + tolMm.toPrecision(3) + ' mm' }] }));
  plotInfo.push(drawPlot(document.getElementById('plot-slip-deg'), { ...base, title: 'slip, degrees', floor: 0.2 * tolDeg,
    series: [{ name: 'from close', colour: '#1f6fd1', y: P.slipCloseDeg },
      { name: 'from settle', colour: '#d17a1f', y: P.slipSettleDeg, dash: [4, 3] }],
    hlines: [{ y: tolDeg, label: 'tolerance ' + tolDeg.toPrecision(3) + '\u00b0' }] }));
  plotInfo.push(drawPlot(document.getElementById('plot-palm'), { ...base, title: "palm's acceleration, m/s\u00b2",
    series: [{ name: '|a| (second differences of the samples)', colour: '#444', y: P.acc }] }));
}
function plotHash() {  // a checksum of the plots' pixels
  let a = 1, b = 0;
  for (const id of ['plot-forces', 'plot-slip-mm', 'plot-slip-deg', 'plot-palm']) {
    const c = document.getElementById(id);
    const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    for (let k = 0; k < px.length; k += 4) { a = (a + px[k] + px[k + 1] + px[k + 2]) % 65521; b = (b + a) % 65521; }
  }
  return b * 65536 + a;
}

// ---- camera, picking, rendering ---------------------------------------------------------------------
function frame() {  // the target and the shown trial's hand, looked at as hand_closed.png looks (else as scene.png)
  const b = new THREE.Box3();
  if (state.trial >= 0 && trialObject.visible) {
    b.setFromObject(trialObject);
    b.union(new THREE.Box3().setFromObject(handRoot));
  } else {
    b.setFromObject(staticTarget || trialObject);
  }
  const centre = b.getCenter(new THREE.Vector3());
  // the bounding sphere of the object and the hand just fits the view's height
  const radius = Math.max(0.03, 0.5 * b.getSize(new THREE.Vector3()).length());
  const dir = (D.view_dir_W ? new THREE.Vector3(...D.view_dir_W) : new THREE.Vector3(0.55, 0.9, -0.5)).normalize();
  const dist = radius / Math.sin((camera.fov * Math.PI) / 360) * 1.05;
  camera.position.copy(centre).addScaledVector(dir, -dist);
  controls.target.copy(centre);
  camera.near = dist / 200;
  camera.far = dist * 20;
  camera.updateProjectionMatrix();
  controls.update();
}
function resize() {
  const w = Math.max(1, box.clientWidth), h = Math.max(1, box.clientHeight);
  renderer.setSize(w, h, false);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  render();
}
function render() { renderer.render(scene, camera); }

const raycaster = new THREE.Raycaster();
raycaster.params.Points.threshold = 0.003;
const tooltip = document.getElementById('tooltip');
function labelOf(o) {
  for (; o; o = o.parent) if (o.userData && o.userData.label) return o.userData.label;
  return null;
}
function visibleChain(o) {
  for (; o; o = o.parent) if (!o.visible) return false;
  return true;
}
function pick(clientX, clientY) {
  const r = renderer.domElement.getBoundingClientRect();
  const ndc = new THREE.Vector2(((clientX - r.left) / r.width) * 2 - 1, -((clientY - r.top) / r.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  const hit = raycaster.intersectObjects(scene.children, true).find((h) => visibleChain(h.object) && labelOf(h.object));
  return hit ? { label: labelOf(hit.object), point: hit.point } : null;
}
let downAt = null;
renderer.domElement.addEventListener('pointerdown', (e) => { downAt = [e.clientX, e.clientY]; });
renderer.domElement.addEventListener('pointerup', (e) => {
  if (!downAt || Math.hypot(e.clientX - downAt[0], e.clientY - downAt[1]) > 4) return;  // a drag orbits
  const hit = pick(e.clientX, e.clientY);
  const r = box.getBoundingClientRect();
  tooltip.hidden = !hit;
  if (hit) {
    const p = hit.point;
    tooltip.textContent = hit.label + '  @ (' + p.x.toFixed(3) + ', ' + p.y.toFixed(3) + ', ' + p.z.toFixed(3) + ') m';
    tooltip.style.left = e.clientX - r.left + 12 + 'px';
    tooltip.style.top = e.clientY - r.top + 12 + 'px';
  }
  window.__report.picked = hit ? hit.label : null;
});
controls.addEventListener('change', () => { tooltip.hidden = true; render(); });
window.addEventListener('resize', resize);

// ---- start ----------------------------------------------------------------------------------------
const held = TRIALS.filter((t) => t.outcome === 'held').length;
document.getElementById('summary').textContent = 'scene ' + D.scene_file + ', part ' + D.part + ', seed ' + D.info.seed +
  ' \u2014 verdict ' + D.info.verdict + (D.info.best_trial != null ? ' (grasp #' + D.info.best_trial + ')' : '') + ' \u2014 ' +
  TRIALS.length + ' trials, ' + held + ' held' + (TRIALS_DOC && TRIALS_DOC.scene_hash ? ' \u2014 scene hash ' + TRIALS_DOC.scene_hash : '');
document.getElementById('cap').textContent = String(D.cloud_cap);
document.querySelectorAll('input[name=phase]').forEach((r) => r.addEventListener('change', () => showTrial(state.trial, r.value)));
document.getElementById('timeline').addEventListener('input', (e) => { stop(); showSample(Number(e.target.value)); });
document.getElementById('play').addEventListener('click', play);
buildTable();
buildLegend();
buildLayers();
resize();
const first = TRIALS.length ? Math.max(0, TRIALS.findIndex((t) => t.index === D.info.best_trial)) : -1;
showTrial(first, 'closed');
frame();  // after the trial is shown: framed on its object and hand
render();
document.getElementById('status').hidden = true;

// for tests and benchmarks (tests/browser/): the shown state, pixels, screen positions
function readPixels(x, y, w, h) {  // CSS pixels from the canvas's top left; RGB rows from the top
  render();
  const gl = renderer.getContext();
  const H = renderer.domElement.height;
  const out = new Uint8Array(4 * w * h);
  gl.readPixels(x, H - y - h, w, h, gl.RGBA, gl.UNSIGNED_BYTE, out);
  const rows = [];
  for (let r = h - 1; r >= 0; --r) for (let c = 0; c < w; ++c) rows.push(out[4 * (r * w + c)], out[4 * (r * w + c) + 1], out[4 * (r * w + c) + 2]);
  return rows;
}
window.__report = {
  data: D, trials: TRIALS_DOC, state, showTrial, showSample, render, readPixels, picked: null,
  linkPoses: (X_WH, joints) => linkPoses(poseMatrix(X_WH), joints).map((m) => (m ? m.elements.slice() : null)),
  size: () => [renderer.domElement.width, renderer.domElement.height],
  screenOf: (p) => {  // a point of W in canvas pixels from the top left
    const v = new THREE.Vector3(p[0], p[1], p[2]).project(camera);
    return [(v.x + 1) / 2 * renderer.domElement.width, (1 - v.y) / 2 * renderer.domElement.height];
  },
  objectCentre: () => {  // the shown object's centre in W
    const o = trialObject.visible ? trialObject : staticTarget;
    const b = new THREE.Box3().setFromObject(o);
    return b.getCenter(new THREE.Vector3()).toArray();
  },
  objectColour: () => css(C.object),
  plots: () => plotInfo.map((p) => ({ ...p })),  // what each plot drew: title, series, y_max, t, axes
  plotHash,
  hash: () => {  // a checksum of the whole canvas
    const [w, h] = [renderer.domElement.width, renderer.domElement.height];
    const px = readPixels(0, 0, w, h);
    let a = 1, b = 0;
    for (let k = 0; k < px.length; ++k) { a = (a + px[k]) % 65521; b = (b + a) % 65521; }
    return b * 65536 + a;
  },
};
window.__report.firstFrameMs = performance.now();
window.__report.ready = true;
