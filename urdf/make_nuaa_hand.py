#!/usr/bin/env python3
"""Writes nuaa_hand.urdf: a five-finger anthropomorphic hand after the NUAA hand
(paper Fig. 6). Masses and inertias follow from the box/sphere shapes and a
density, so they are consistent by construction. Run: python3 make_nuaa_hand.py"""
import math

DENSITY = 1500.0  # kg/m^3, aluminium/plastic mix of a small robot hand
PALM = (0.105, 0.085, 0.025)  # x (thumb->fingers), y (across the fingers), z (palm normal)
MCP_X = 0.058  # finger/thumb flexion axes at x = +-MCP_X, z = 0
PAD = 0.016  # phalanx thickness (pad normal) and finger width
GRASP_DEPTH = 0.070  # grasp frame G origin above the palm frame H along +z
# finger: (name, y, proximal, middle, distal)
FINGERS = [("index", -0.0285, 0.045, 0.026, 0.020), ("middle", -0.0095, 0.048, 0.028, 0.021),
           ("ring", 0.0095, 0.045, 0.027, 0.020), ("little", 0.0285, 0.036, 0.021, 0.018)]
THUMB = dict(opp_x=-0.035, metacarpal=MCP_X - 0.035, proximal=0.045, distal=0.035, width=0.020)
MAX_OPENING = 2 * (MCP_X - PAD / 2)  # pads parallel, phalanges perpendicular to the palm
# fingertip pinch for narrow pairs: the tips' leading end-face edges meet at the pinch frame P,
# PINCH_DEPTH above the palm frame; a table of joint positions by tip separation, solved below (planar kinematics, x-z of H)
PINCH_DEPTH = 0.050
PINCH_MAX_WIDTH = 0.035
PINCH_WIDTHS = [0.005 * k for k in range(2, 13)]  # 10 .. 60 mm

def thumb_tip(a, b):
    # the thumb's contact point in H (x, z): the edge of its distal end face that leads toward +x (a
    # tilted end face meets the pair's face with that edge first); the thumb flexes
    # about +y, extended along -x, its pad normal is +z of the link
    t = THUMB
    x0 = t["opp_x"] - t["metacarpal"]
    cx = x0 - t["proximal"] * math.cos(a) - t["distal"] * math.cos(a + b)
    cz = t["proximal"] * math.sin(a) + t["distal"] * math.sin(a + b)
    nx, nz = math.sin(a + b), math.cos(a + b)
    return cx + PAD / 2 * nx, cz + PAD / 2 * nz  # the lower edge, leading while the tip points up

def finger_tip(f, a, b):
    # a finger's contact point in H: the edge of its distal end face that leads toward -x; fingers
    # flex about -y, extended along +x, the DIP mimics 0.7 PIP, pad normal +z of the link
    _, _, lp, lm, ld = f
    phi = a + 1.7 * b
    cx = MCP_X + lp * math.cos(a) + lm * math.cos(a + b) + ld * math.cos(phi)
    cz = lp * math.sin(a) + lm * math.sin(a + b) + ld * math.sin(phi)
    nx, nz = -math.sin(phi), math.cos(phi)
    return cx - PAD / 2 * nx, cz - PAD / 2 * nz  # the upper edge, leading while the tip points down

def solve_tip(tip, target, amax, bmax):
    # the joint pair within limits whose tip is nearest the target: a grid, then a finer grid around it
    best = None
    lo_a, hi_a, lo_b, hi_b = 0.0, amax, 0.0, bmax
    for _ in range(4):
        n = 60
        for i in range(n + 1):
            a = lo_a + (hi_a - lo_a) * i / n
            for j in range(n + 1):
                b = lo_b + (hi_b - lo_b) * j / n
                x, z = tip(a, b)
                e = (x - target[0]) ** 2 + (z - target[1]) ** 2
                if best is None or e < best[0]:
                    best = (e, a, b)
        da, db = (hi_a - lo_a) / n * 2, (hi_b - lo_b) / n * 2
        lo_a, hi_a = max(0.0, best[1] - da), min(amax, best[1] + da)
        lo_b, hi_b = max(0.0, best[2] - db), min(bmax, best[2] + db)
    return best[1], best[2], math.sqrt(best[0])

PINCH_JOINTS = ["thumb_mcp_flex", "thumb_ip_flex"] + [f"{f[0]}_{j}" for f in FINGERS for j in ("mcp_flex", "pip_flex")]
def pinch_pose(width):
    a, b, _ = solve_tip(thumb_tip, (-width / 2, PINCH_DEPTH), 2.0, 1.6)
    q = [a, b]
    for f in FINGERS:
        a, b, _ = solve_tip(lambda a, b: finger_tip(f, a, b), (width / 2, PINCH_DEPTH), 2.0, 1.8)
        q += [a, b]
    return q

out = []
def w(s): out.append(s)

# ---- VISUALS: visual geometry (README.md, "Visual geometry"): what the pictures draw; physics never sees it.
# Every shape lies inside the link's collision box, except the spheres at the joints (they fill the notch
# a bent joint's boxes leave on the back of the finger) and the thenar sphere, so a picture does not show
# the hand reaching where its collision shapes do not (README.md, "Visual geometry").
SKIN_RGBA = None  # no <material>: drawn in the picture's hand colour
PAD_RGBA = "0.32 0.55 0.78 1"  # the contact pads: the collision box faces that touch (+z of each digit)
PAD_T = 0.003  # pad thickness, flush with the collision box's pad face
PALM_R = 0.008  # palm edge radius
THENAR_R = 0.0105  # the sphere at the thumb's MCP joint

def visual(geom, xyz=(0, 0, 0), rpy=(0, 0, 0), rgba=SKIN_RGBA, material="pads"):
    o = '<origin xyz="%.6g %.6g %.6g" rpy="%.6g %.6g %.6g"/>' % (tuple(xyz) + tuple(rpy))
    mat = f'<material name="{material}"><color rgba="{rgba}"/></material>' if rgba else ""
    return f'    <visual>{o}<geometry>{geom}</geometry>{mat}</visual>'

def cyl_x(r, x0, x1, y=0.0, z=0.0):  # a cylinder along x from x0 to x1
    return visual(f'<cylinder radius="{r:.6g}" length="{x1 - x0:.6g}"/>', ((x0 + x1) / 2, y, z), (0, math.pi / 2, 0))

def sphere(r, xyz):
    return visual(f'<sphere radius="{r:.6g}"/>', xyz)

def phalanx_visuals(length, width, sign, tip):
    # a digit's phalanx along sign*x from its joint (x = 0) to x = sign*length, section width (y) x PAD (z):
    # rounded sides (one cylinder of radius PAD/2, or two side by side for a wider digit), a sphere at the
    # far joint, or a rounded fingertip that ends where the box ends, and the pad on +z, flush with the
    # box's pad face and running to the box's end at the tip (the pinch touches with the tip's pad edge)
    r = PAD / 2
    ys = [0.0] if width <= PAD + 1e-9 else [-(width - PAD) / 2, (width - PAD) / 2]
    end = length - r if tip else length
    v = []
    for y in ys:
        v.append(cyl_x(r, 0.0, sign * end, y) if sign > 0 else cyl_x(r, sign * end, 0.0, y))
        v.append(sphere(r, (sign * end, y, 0)))
    x0, x1 = 0.001, length - (0.0 if tip else 0.001)
    cx = sign * (x0 + x1) / 2
    v.append(visual('<box size="%.6g %.6g %.6g"/>' % (x1 - x0, width - 0.002, PAD_T), (cx, 0, r - PAD_T / 2),
                    rgba=PAD_RGBA))
    return v

def palm_visuals(size, center=(0.0, 0.0, 0.0)):
    # a box with rounded edges and corners (radius PALM_R): three crossed boxes, a cylinder along each
    # of the 12 edges and a sphere at each of the 8 corners, all inside the palm box
    X, Y, Z = size
    r = PALM_R
    cx, cy, cz = center
    v = [visual('<box size="%.6g %.6g %.6g"/>' % (X, Y - 2 * r, Z - 2 * r), center),
         visual('<box size="%.6g %.6g %.6g"/>' % (X - 2 * r, Y, Z - 2 * r), center),
         visual('<box size="%.6g %.6g %.6g"/>' % (X - 2 * r, Y - 2 * r, Z), center)]
    hx, hy, hz = X / 2 - r, Y / 2 - r, Z / 2 - r
    for sy in (-1, 1):
        for sz in (-1, 1):
            v.append(visual(f'<cylinder radius="{r:.6g}" length="{2 * hx:.6g}"/>', (cx, cy + sy * hy, cz + sz * hz),
                            (0, math.pi / 2, 0)))
    for sx in (-1, 1):
        for sz in (-1, 1):
            v.append(visual(f'<cylinder radius="{r:.6g}" length="{2 * hy:.6g}"/>', (cx + sx * hx, cy, cz + sz * hz),
                            (math.pi / 2, 0, 0)))
    for sx in (-1, 1):
        for sy in (-1, 1):
            v.append(visual(f'<cylinder radius="{r:.6g}" length="{2 * hz:.6g}"/>', (cx + sx * hx, cy + sy * hy, cz)))
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                v.append(sphere(r, (cx + sx * hx, cy + sy * hy, cz + sz * hz)))
    return v


def box_inertia(m, x, y, z):
    return (m / 12 * (y * y + z * z), m / 12 * (x * x + z * z), m / 12 * (x * x + y * y))

def link_box(name, size, xyz, visuals=None):
    # visuals: the link's <visual> lines (VISUALS above); the collision box and the inertia are the physics
    m = DENSITY * size[0] * size[1] * size[2]
    ixx, iyy, izz = box_inertia(m, *size)
    o = "%.6g %.6g %.6g" % xyz
    s = "%.6g %.6g %.6g" % size
    w(f'  <link name="{name}">')
    w(f'    <inertial><origin xyz="{o}" rpy="0 0 0"/><mass value="{m:.6g}"/>'
      f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/></inertial>')
    for v in visuals if visuals is not None else [visual(f'<box size="{s}"/>', xyz)]:
        w(v)
    w(f'    <collision><origin xyz="{o}" rpy="0 0 0"/><geometry><box size="{s}"/></geometry></collision>')
    w('  </link>')
    return m

def link_knuckle(name):
    m, r = 0.005, 0.006  # r: the sphere the inertia is computed from (the knuckle has no collision shape)
    i = 0.4 * m * r * r
    w(f'  <link name="{name}">')
    w(f'    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{m}"/>'
      f'<inertia ixx="{i:.6g}" ixy="0" ixz="0" iyy="{i:.6g}" iyz="0" izz="{i:.6g}"/></inertial>')
    w('    <!-- visual: the MCP knuckle, as thick as the finger -->')
    w(visual(f'<sphere radius="{PAD / 2:.6g}"/>'))
    w('  </link>')
    return m

def joint(name, jtype, parent, child, xyz, axis, lower, upper, effort, vel=3.0, damping=0.01, mimic=None):
    w(f'  <joint name="{name}" type="{jtype}">')
    w(f'    <parent link="{parent}"/><child link="{child}"/>')
    w('    <origin xyz="%.6g %.6g %.6g" rpy="0 0 0"/>' % xyz)
    w('    <axis xyz="%g %g %g"/>' % axis)
    w(f'    <limit lower="{lower}" upper="{upper}" effort="{effort}" velocity="{vel}"/>')
    w(f'    <dynamics damping="{damping}" friction="0"/>')
    if mimic:
        w(f'    <mimic joint="{mimic[0]}" multiplier="{mimic[1]}" offset="0"/>')
    w('  </joint>')

w('<?xml version="1.0"?>')
w('<!-- Generated by make_nuaa_hand.py; see README.md for frames, dimensions and the joint table. -->')
w('<robot name="nuaa_hand">')
w('  <!-- graspsim hand description: read by graspsim (urdfdom ignores it). -->')
w(f'  <graspsim palm="palm" grasp_frame="grasp_frame" max_opening_m="{MAX_OPENING:.4f}" thumb="thumb" fingers="index middle ring little">')
for f in FINGERS:
    w(f'    <close joint="{f[0]}_mcp_flex" open="0.9"/>')
    w(f'    <close joint="{f[0]}_pip_flex" open="0.1"/>')
    w(f'    <hold joint="{f[0]}_abduction" position="0"/>')
w('    <hold joint="thumb_opposition" position="0"/>')
w('    <close joint="thumb_mcp_flex" open="0.9" anvil="true"/>')
w('    <close joint="thumb_ip_flex" open="0.1" anvil="true"/>')
w(f'    <pinch grasp_frame="pinch_frame" max_width_m="{PINCH_MAX_WIDTH:.4f}" joints="{" ".join(PINCH_JOINTS)}">')
for width in PINCH_WIDTHS:
    w(f'      <pose width_m="{width:.3f}" q="' + " ".join("%.4f" % v for v in pinch_pose(width)) + '"/>')
w('    </pinch>')
w('  </graspsim>')
total = link_box("palm", PALM, (0, 0, 0), palm_visuals(PALM))
w('  <!-- grasp frame G: where thumb and finger pads meet when closing (frame only, no mass) -->')
w('  <link name="grasp_frame"/>')
w('  <joint name="grasp_frame_fixed" type="fixed"><parent link="palm"/><child link="grasp_frame"/>'
  f'<origin xyz="0 0 {GRASP_DEPTH}" rpy="{math.pi:.17g} 0 0"/></joint>')
w('  <!-- pinch frame P: where the fingertips meet in a pinch (frame only, no mass) -->')
w('  <link name="pinch_frame"/>')
w('  <joint name="pinch_frame_fixed" type="fixed"><parent link="palm"/><child link="pinch_frame"/>'
  f'<origin xyz="0 0 {PINCH_DEPTH}" rpy="{math.pi:.17g} 0 0"/></joint>')
for name, y, lp, lm, ld in FINGERS:
    total += link_knuckle(f"{name}_knuckle")
    joint(f"{name}_abduction", "revolute", "palm", f"{name}_knuckle", (MCP_X, y, 0), (0, 0, 1), -0.25, 0.25, 0.3)
    total += link_box(f"{name}_proximal", (lp, PAD, PAD), (lp / 2, 0, 0), phalanx_visuals(lp, PAD, 1, False))
    joint(f"{name}_mcp_flex", "revolute", f"{name}_knuckle", f"{name}_proximal", (0, 0, 0), (0, -1, 0), 0.0, 2.0, 0.6)
    total += link_box(f"{name}_middle", (lm, PAD, PAD), (lm / 2, 0, 0), phalanx_visuals(lm, PAD, 1, False))
    joint(f"{name}_pip_flex", "revolute", f"{name}_proximal", f"{name}_middle", (lp, 0, 0), (0, -1, 0), 0.0, 1.8, 0.4)
    total += link_box(f"{name}_distal", (ld, PAD, PAD), (ld / 2, 0, 0), phalanx_visuals(ld, PAD, 1, True))
    joint(f"{name}_dip_flex", "revolute", f"{name}_middle", f"{name}_distal", (lm, 0, 0), (0, -1, 0), 0.0, 1.4, 0.3,
          mimic=(f"{name}_pip_flex", 0.7))
t = THUMB
# the thumb's base: its metacarpal lies inside the palm; a sphere at its MCP joint, where it leaves the palm,
# is the thenar bulge
total += link_box("thumb_metacarpal", (t["metacarpal"], t["width"], PAD), (-t["metacarpal"] / 2, 0, -0.004),
                  [sphere(THENAR_R, (-t["metacarpal"], 0, 0))])
joint("thumb_opposition", "revolute", "palm", "thumb_metacarpal", (t["opp_x"], 0, 0), (1, 0, 0), -0.6, 0.6, 1.5)
total += link_box("thumb_proximal", (t["proximal"], t["width"], PAD), (-t["proximal"] / 2, 0, 0),
                  phalanx_visuals(t["proximal"], t["width"], -1, False))
joint("thumb_mcp_flex", "revolute", "thumb_metacarpal", "thumb_proximal", (-t["metacarpal"], 0, 0), (0, 1, 0), 0.0, 2.0, 2.0)
total += link_box("thumb_distal", (t["distal"], t["width"], PAD), (-t["distal"] / 2, 0, 0),
                  phalanx_visuals(t["distal"], t["width"], -1, True))
joint("thumb_ip_flex", "revolute", "thumb_proximal", "thumb_distal", (-t["proximal"], 0, 0), (0, 1, 0), 0.0, 1.6, 1.2)
w('</robot>')
open("nuaa_hand.urdf", "w").write("\n".join(out) + "\n")
print("total mass %.4f kg, max opening %.4f m" % (total, MAX_OPENING))
