#include "sim/render.h"

#include <GL/gl.h>
#include <GL/osmesa.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "base/error.h"
#include "base/io.h"
#include "base/pose.h"

namespace graspsim::sim {

namespace {

constexpr int kMaxImageSide = 8192;

void CheckImageSize(int width, int height, const std::string& what) {
  if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide)
    throw base::InputError(what, "image size " + std::to_string(width) + "x" + std::to_string(height) +
                                     " is not within 1.." + std::to_string(kMaxImageSide) + " pixels per side");
}

void CheckCamera(const Camera& c) {
  CheckImageSize(c.width, c.height, "camera");
  if (!(std::isfinite(c.fx) && std::isfinite(c.fy) && c.fx > 0 && c.fy > 0 && std::isfinite(c.cx) &&
        std::isfinite(c.cy)))
    throw base::InputError("camera", "intrinsics must be finite with positive focal lengths");
  if (!(c.near_m > 0 && std::isfinite(c.far_m) && c.far_m > c.near_m))
    throw base::InputError("camera", "clipping planes need 0 < near < far");
  if (!base::IsRigid(c.X_WC)) throw base::InputError("camera", "pose X_WC is not a rigid transform");
}

// one drawable: vertices (and normals) in W, unrolled per primitive
struct Item {
  GLenum mode = GL_TRIANGLES;
  std::vector<float> xyz;
  std::vector<float> normals;
  Eigen::Vector3f rgb = Eigen::Vector3f::Ones();
  float point_size = 1.0f;
  int label = -1;
  GLuint list = 0;  // display list of the triangles, compiled at the first draw
};

void PushVec(std::vector<float>& v, const Eigen::Vector3d& p) {
  v.push_back(static_cast<float>(p.x()));
  v.push_back(static_cast<float>(p.y()));
  v.push_back(static_cast<float>(p.z()));
}

// flat-shaded triangles (face normals) or smooth ones (normals from a centre)
Item TrianglesItem(const TriangleMesh& mesh_O, const Eigen::Isometry3d& X_WO, const Eigen::Vector3d* smooth_center_O) {
  Item item;
  item.xyz.reserve(mesh_O.triangles.size() * 9);
  item.normals.reserve(mesh_O.triangles.size() * 9);
  const Eigen::Matrix3d R = X_WO.linear();
  for (const auto& t : mesh_O.triangles) {
    const Eigen::Vector3d& a = mesh_O.vertices[t[0]];
    const Eigen::Vector3d& b = mesh_O.vertices[t[1]];
    const Eigen::Vector3d& c = mesh_O.vertices[t[2]];
    Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    n = len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::UnitZ();
    for (const Eigen::Vector3d* p : {&a, &b, &c}) {
      PushVec(item.xyz, X_WO * *p);
      if (smooth_center_O != nullptr)
        PushVec(item.normals, R * (*p - *smooth_center_O).normalized());
      else
        PushVec(item.normals, R * n);
    }
  }
  return item;
}

// cone along +z from z = 0 (base) to z = length (tip), closed at the base
TriangleMesh MakeCone(double radius, double length, int segments) {
  TriangleMesh m;
  m.vertices.emplace_back(0, 0, length);
  m.vertices.emplace_back(0, 0, 0);
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * M_PI * i / segments;
    m.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a), 0.0);
  }
  for (int i = 0; i < segments; ++i) {
    const int p = 2 + i, q = 2 + (i + 1) % segments;
    m.triangles.emplace_back(0, p, q);
    m.triangles.emplace_back(1, q, p);
  }
  return m;
}

// label -> exact 8-bit colour for the label pass (0 is "none")
void LabelColour(int label, GLubyte out[3]) {
  const unsigned code = label < 0 ? 0u : static_cast<unsigned>(label) + 1u;
  out[0] = static_cast<GLubyte>(code & 0xff);
  out[1] = static_cast<GLubyte>((code >> 8) & 0xff);
  out[2] = static_cast<GLubyte>((code >> 16) & 0xff);
}

}  // namespace

struct Renderer::Impl {
  OSMesaContext ctx = nullptr;
  std::vector<GLubyte> buffer;
  int buffer_width = 0;
  int buffer_height = 0;
  std::vector<Item> items;
  Eigen::AlignedBox3d bounds;
  Eigen::Vector3f background = Eigen::Vector3f::Ones();
  std::vector<float> raw_depth;      // scratch for glReadPixels
  std::vector<uint8_t> rgb_scratch;  // scratch for the label pass
  std::vector<GLuint> stale_lists;   // display lists of cleared items, freed at the next draw

  ~Impl() {
    if (ctx != nullptr) OSMesaDestroyContext(ctx);
  }

  void Bind(int width, int height) {
    if (width != buffer_width || height != buffer_height) {
      buffer.assign(static_cast<size_t>(width) * height * 4, 0);
      buffer_width = width;
      buffer_height = height;
    }
    if (!OSMesaMakeCurrent(ctx, buffer.data(), GL_UNSIGNED_BYTE, width, height))
      throw RenderError("OSMesa: cannot bind the off-screen GL context to a " + std::to_string(width) + "x" +
                        std::to_string(height) + " buffer");
  }

  void Add(Item item) {
    for (size_t i = 0; i + 2 < item.xyz.size(); i += 3)
      bounds.extend(Eigen::Vector3d(item.xyz[i], item.xyz[i + 1], item.xyz[i + 2]));
    items.push_back(std::move(item));
  }

  // draw every item seen by `camera`; label mode draws exact label colours unlit
  void Draw(const Camera& camera, bool label_mode) {
    CheckCamera(camera);
    Bind(camera.width, camera.height);
    for (GLuint list : stale_lists) glDeleteLists(list, 1);
    stale_lists.clear();
    glViewport(0, 0, camera.width, camera.height);
    glDisable(GL_DITHER);
    glDisable(GL_CULL_FACE);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);
    glDepthMask(GL_TRUE);
    if (label_mode)
      glClearColor(0.f, 0.f, 0.f, 1.f);
    else
      glClearColor(background.x(), background.y(), background.z(), 1.f);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

    // projection straight from the intrinsics: optical-frame point -> clip
    // coordinates with w = z; pixel u's centre lands on window x = u + 0.5 and
    // image row v on window row H-1-v (GL's origin is bottom-left)
    const double W = camera.width, H = camera.height, n = camera.near_m, f = camera.far_m;
    Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
    P(0, 0) = 2.0 * camera.fx / W;
    P(0, 2) = (2.0 * camera.cx + 1.0 - W) / W;
    P(1, 1) = -2.0 * camera.fy / H;
    P(1, 2) = (H - 2.0 * camera.cy - 1.0) / H;
    P(2, 2) = (f + n) / (f - n);
    P(2, 3) = -2.0 * f * n / (f - n);
    P(3, 2) = 1.0;
    glMatrixMode(GL_PROJECTION);
    glLoadMatrixd(P.data());  // Eigen is column-major, as GL

    // headlight fixed in the camera: set while the modelview is identity
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    if (!label_mode) {
      const GLfloat light_dir[4] = {-0.3f, -0.4f, -1.0f, 0.0f};  // towards the light: up-left, behind the camera
      const GLfloat diffuse[4] = {0.7f, 0.7f, 0.7f, 1.f};
      const GLfloat ambient[4] = {0.f, 0.f, 0.f, 1.f};
      const GLfloat global_ambient[4] = {0.3f, 0.3f, 0.3f, 1.f};
      const GLfloat no_specular[4] = {0.f, 0.f, 0.f, 1.f};
      glLightfv(GL_LIGHT0, GL_POSITION, light_dir);
      glLightfv(GL_LIGHT0, GL_DIFFUSE, diffuse);
      glLightfv(GL_LIGHT0, GL_AMBIENT, ambient);
      glLightfv(GL_LIGHT0, GL_SPECULAR, no_specular);
      glLightModelfv(GL_LIGHT_MODEL_AMBIENT, global_ambient);
      glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);  // meshes with inward triangles still shade
      glEnable(GL_LIGHT0);
      glEnable(GL_COLOR_MATERIAL);
      glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
      glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, no_specular);
      glEnable(GL_NORMALIZE);
    }
    const Eigen::Matrix4d X_CW = camera.X_WC.inverse(Eigen::Isometry).matrix();
    glLoadMatrixd(X_CW.data());

    // items; in colour mode surfaces are pushed back a little so that points
    // lying on them stay visible (depth and label passes stay exact)
    const Eigen::Vector3f eye_W = camera.X_WC.translation().cast<float>();
    glEnableClientState(GL_VERTEX_ARRAY);
    for (Item& item : items) {
      const GLsizei count = static_cast<GLsizei>(item.xyz.size() / 3);
      if (count == 0) continue;
      const bool lit = !label_mode && !item.normals.empty();
      if (lit) {
        glEnable(GL_LIGHTING);
        glShadeModel(GL_SMOOTH);
        glEnableClientState(GL_NORMAL_ARRAY);
        glNormalPointer(GL_FLOAT, 0, item.normals.data());
        glEnable(GL_POLYGON_OFFSET_FILL);
        glPolygonOffset(1.0f, 1.0f);
      } else {
        glDisable(GL_LIGHTING);
        glShadeModel(GL_FLAT);
        glDisableClientState(GL_NORMAL_ARRAY);
        glDisable(GL_POLYGON_OFFSET_FILL);
      }
      if (label_mode) {
        GLubyte c[3];
        LabelColour(item.label, c);
        glColor3ub(c[0], c[1], c[2]);
      } else {
        glColor3f(item.rgb.x(), item.rgb.y(), item.rgb.z());
      }
      if (item.mode == GL_POINTS) glPointSize(item.point_size);
      glVertexPointer(3, GL_FLOAT, 0, item.xyz.data());
      if (lit && item.mode == GL_POINTS) {
        // shaded points facing away from the camera would show through the gaps
        std::vector<GLuint> front;
        front.reserve(count);
        for (GLsizei k = 0; k < count; ++k) {
          const Eigen::Vector3f p(&item.xyz[3 * k]), nrm(&item.normals[3 * k]);
          if (nrm.dot(eye_W - p) > 0) front.push_back(static_cast<GLuint>(k));
        }
        if (!front.empty())
          glDrawElements(GL_POINTS, static_cast<GLsizei>(front.size()), GL_UNSIGNED_INT, front.data());
      } else if (item.mode == GL_TRIANGLES) {
        // triangles go through a display list: the vertices stay in GL between frames
        if (item.list == 0) {
          item.list = glGenLists(1);
          glEnableClientState(GL_NORMAL_ARRAY);
          glNormalPointer(GL_FLOAT, 0, item.normals.data());
          glNewList(item.list, GL_COMPILE);
          glDrawArrays(GL_TRIANGLES, 0, count);
          glEndList();
          if (!lit) glDisableClientState(GL_NORMAL_ARRAY);
        }
        glCallList(item.list);
      } else {
        glDrawArrays(item.mode, 0, count);
      }
    }
    glDisableClientState(GL_VERTEX_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    glFinish();
    const GLenum err = glGetError();
    if (err != GL_NO_ERROR) throw RenderError("OpenGL error " + std::to_string(err) + " while rendering");
  }

  // the bound colour buffer as RGB, rows top to bottom
  void ReadColour(int width, int height, std::vector<uint8_t>& rgb) const {
    rgb.resize(static_cast<size_t>(width) * height * 3);
    for (int v = 0; v < height; ++v) {
      const GLubyte* src = &buffer[static_cast<size_t>(height - 1 - v) * width * 4];
      uint8_t* dst = &rgb[static_cast<size_t>(v) * width * 3];
      for (int u = 0; u < width; ++u) {
        dst[3 * u + 0] = src[4 * u + 0];
        dst[3 * u + 1] = src[4 * u + 1];
        dst[3 * u + 2] = src[4 * u + 2];
      }
    }
  }

  // depth buffer -> metric z: d = f (z - n) / ((f - n) z)  =>  z = n f / (f - d (f - n))
  std::vector<float> ReadDepth(const Camera& camera) {
    const int width = camera.width, height = camera.height;
    std::vector<float>& raw = raw_depth;  // reused: fresh pages cost more than the copy
    raw.resize(static_cast<size_t>(width) * height);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width, height, GL_DEPTH_COMPONENT, GL_FLOAT, raw.data());
    const double n = camera.near_m, f = camera.far_m;
    std::vector<float> depth(raw.size());
    for (int v = 0; v < height; ++v) {
      const float* src = &raw[static_cast<size_t>(height - 1 - v) * width];
      float* dst = &depth[static_cast<size_t>(v) * width];
      for (int u = 0; u < width; ++u) {
        const double d = src[u];
        dst[u] = d >= 1.0 ? std::numeric_limits<float>::infinity() : static_cast<float>(n * f / (f - d * (f - n)));
      }
    }
    return depth;
  }
};

Camera MakeCamera(const Eigen::Isometry3d& X_WC, int width, int height, double vertical_fov_deg) {
  CheckImageSize(width, height, "camera");
  if (!(vertical_fov_deg > 0 && vertical_fov_deg < 179))
    throw base::InputError("camera", "vertical field of view must be within (0, 179) degrees");
  Camera c;
  c.X_WC = X_WC;
  c.width = width;
  c.height = height;
  c.fy = 0.5 * height / std::tan(0.5 * vertical_fov_deg * M_PI / 180.0);
  c.fx = c.fy;
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye_W, const Eigen::Vector3d& target_W, const Eigen::Vector3d& up_W) {
  const Eigen::Vector3d d = target_W - eye_W;
  if (!(d.norm() > 1e-12)) throw base::InputError("camera", "eye and target coincide");
  const Eigen::Vector3d z = d.normalized();
  Eigen::Vector3d x = z.cross(up_W);  // right = forward x up
  if (!(x.norm() > 1e-9 * std::max(1.0, up_W.norm())))
    throw base::InputError("camera", "up direction is parallel to the view direction");
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // down
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = eye_W;
  return X;
}

Camera FramingCamera(const Eigen::AlignedBox3d& box_W, int width, int height, const Eigen::Vector3d& view_dir_W,
                     const Eigen::Vector3d& up_W, double vertical_fov_deg) {
  if (box_W.isEmpty()) throw base::InputError("camera", "nothing to frame (empty scene)");
  const Eigen::Vector3d center = box_W.center();
  const double radius = std::max(0.5 * box_W.diagonal().norm(), 1e-3);
  Camera c = MakeCamera(Eigen::Isometry3d::Identity(), width, height, vertical_fov_deg);
  // distance at which the bounding sphere fills 90 % of the smaller side
  const double half_px = 0.45 * std::min(width, height);
  const double half_angle = std::atan(half_px / c.fy);
  const double dist = radius / std::sin(half_angle);
  Eigen::Vector3d dir = view_dir_W.normalized();
  Eigen::Vector3d up = up_W;
  if (dir.cross(up).norm() < 1e-6) up = Eigen::Vector3d::UnitY();
  c.X_WC = LookAt(center - dist * dir, center, up);
  c.near_m = std::max(1e-3, dist - 2.0 * radius);
  c.far_m = dist + 2.0 * radius;
  return c;
}

Eigen::Vector2d ProjectToPixel(const Camera& camera, const Eigen::Vector3d& p_W, double* depth_m) {
  const Eigen::Vector3d p_C = camera.X_WC.inverse(Eigen::Isometry) * p_W;
  if (depth_m != nullptr) *depth_m = p_C.z();
  return {camera.fx * p_C.x() / p_C.z() + camera.cx, camera.fy * p_C.y() / p_C.z() + camera.cy};
}

Renderer::Renderer(int width, int height) : impl_(std::make_unique<Impl>()) {
  CheckImageSize(width, height, "renderer");
  // Mesa 22's OSMesa crashes (instead of failing) on a driver it cannot load
  if (const char* driver = std::getenv("GALLIUM_DRIVER")) {
    const std::string d = driver;
    if (!d.empty() && d != "llvmpipe" && d != "softpipe" && d != "swr")
      throw RenderError("OSMesa: no off-screen OpenGL context available (GALLIUM_DRIVER=" + d +
                        " is not a software driver; use llvmpipe or softpipe)");
  }
  impl_->ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (impl_->ctx == nullptr)
    throw RenderError("OSMesa: no off-screen OpenGL context available (OSMesaCreateContextExt failed)");
  impl_->Bind(width, height);
}

Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

void Renderer::Clear() {
  for (const Item& item : impl_->items)
    if (item.list != 0) impl_->stale_lists.push_back(item.list);
  impl_->items.clear();
  impl_->bounds.setEmpty();
}

void Renderer::SetBackground(const Eigen::Vector3f& rgb) { impl_->background = rgb; }

void Renderer::AddMesh(const TriangleMesh& mesh_O, const Eigen::Isometry3d& X_WO, const Eigen::Vector3f& rgb,
                       int label) {
  if (mesh_O.triangles.empty()) throw base::InputError("renderer", "mesh has no triangles");
  for (const auto& t : mesh_O.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || static_cast<size_t>(t[k]) >= mesh_O.vertices.size())
        throw base::InputError("renderer", "mesh triangle refers to a missing vertex");
  Item item = TrianglesItem(mesh_O, X_WO, nullptr);
  item.rgb = rgb;
  item.label = label;
  impl_->Add(std::move(item));
}

void Renderer::AddPoints(const base::PointCloud& cloud_C, const Eigen::Isometry3d& X_WC, const Eigen::Vector3f& rgb,
                         float point_size_px, int label) {
  Item item;
  item.mode = GL_POINTS;
  item.rgb = rgb;
  item.label = label;
  item.point_size = std::max(1.0f, point_size_px);
  item.xyz.reserve(cloud_C.size() * 3);
  const bool with_normals = cloud_C.normals.size() == cloud_C.points.size();
  for (size_t i = 0; i < cloud_C.size(); ++i) {
    const Eigen::Vector3f& p = cloud_C.points[i];
    if (!p.allFinite()) continue;
    if (with_normals && !cloud_C.normals[i].allFinite()) continue;
    PushVec(item.xyz, X_WC * p.cast<double>());
    if (with_normals) PushVec(item.normals, X_WC.linear() * cloud_C.normals[i].cast<double>());
  }
  impl_->Add(std::move(item));
}

void Renderer::AddSphere(const Eigen::Vector3d& center_W, double radius_m, const Eigen::Vector3f& rgb, int label) {
  if (!(radius_m > 0)) throw base::InputError("renderer", "sphere radius must be positive");
  static const TriangleMesh unit = MakeIcosphere(1.0, 3);
  TriangleMesh m = unit;
  for (auto& v : m.vertices) v *= radius_m;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.translation() = center_W;
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  Item item = TrianglesItem(m, X_WO, &zero);
  item.rgb = rgb;
  item.label = label;
  impl_->Add(std::move(item));
}

void Renderer::AddArrow(const Eigen::Vector3d& from_W, const Eigen::Vector3d& to_W, double shaft_radius_m,
                        const Eigen::Vector3f& rgb, int label) {
  const Eigen::Vector3d d = to_W - from_W;
  const double length = d.norm();
  if (!(length > 0)) return;
  if (!(shaft_radius_m > 0)) throw base::InputError("renderer", "arrow shaft radius must be positive");
  // head: a cone of 2.2 radii, at most half the arrow long
  const double head_length = std::min(0.5 * length, 7.0 * shaft_radius_m);
  const double shaft_length = length - head_length;
  Eigen::Isometry3d X_WA = Eigen::Isometry3d::Identity();  // arrow frame: +z along the arrow, origin at `from`
  X_WA.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d / length).toRotationMatrix();
  X_WA.translation() = from_W;
  TriangleMesh arrow_A;
  if (shaft_length > 0) {
    Eigen::Isometry3d X_AS = Eigen::Isometry3d::Identity();
    X_AS.translation().z() = 0.5 * shaft_length;
    arrow_A = TransformMesh(MakeCylinder(shaft_radius_m, shaft_length, 16), X_AS);
  }
  Eigen::Isometry3d X_AH = Eigen::Isometry3d::Identity();
  X_AH.translation().z() = shaft_length;
  AppendMesh(arrow_A, TransformMesh(MakeCone(2.2 * shaft_radius_m, head_length, 20), X_AH));
  Item item = TrianglesItem(arrow_A, X_WA, nullptr);
  item.rgb = rgb;
  item.label = label;
  impl_->Add(std::move(item));
}

size_t Renderer::item_count() const { return impl_->items.size(); }

Eigen::AlignedBox3d Renderer::Bounds() const { return impl_->bounds; }

Image Renderer::RenderColor(const Camera& camera) {
  impl_->Draw(camera, false);
  Image image;
  image.width = camera.width;
  image.height = camera.height;
  impl_->ReadColour(camera.width, camera.height, image.rgb);
  return image;
}

std::vector<float> Renderer::RenderDepth(const Camera& camera) {
  impl_->Draw(camera, true);
  return impl_->ReadDepth(camera);
}

DepthFrame Renderer::RenderDepthAndLabels(const Camera& camera) {
  impl_->Draw(camera, true);
  DepthFrame frame;
  frame.width = camera.width;
  frame.height = camera.height;
  frame.depth_m = impl_->ReadDepth(camera);
  std::vector<uint8_t>& rgb = impl_->rgb_scratch;
  impl_->ReadColour(camera.width, camera.height, rgb);
  frame.labels.resize(frame.depth_m.size());
  for (size_t i = 0; i < frame.labels.size(); ++i) {
    const unsigned code = rgb[3 * i] | (rgb[3 * i + 1] << 8) | (rgb[3 * i + 2] << 16);
    frame.labels[i] = static_cast<int>(code) - 1;
  }
  return frame;
}

void SavePng(const std::string& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0 || image.rgb.size() != static_cast<size_t>(image.width) * image.height * 3)
    throw base::InputError(path, "cannot write an empty or malformed image (" + std::to_string(image.width) + "x" +
                                     std::to_string(image.height) + ")");
  base::CheckWritablePath(path);
  // encoded in memory, then the one checked writer (base/io.h): libpng's stdio writer would not
  // report every short write
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  png_alloc_size_t size = PNG_IMAGE_PNG_SIZE_MAX(png);
  std::string bytes(static_cast<size_t>(size), '\0');
  if (!png_image_write_to_memory(&png, bytes.data(), &size, 0, image.rgb.data(), image.width * 3, nullptr)) {
    const std::string why = png.message;
    png_image_free(&png);
    throw base::InputError(path, "cannot encode PNG: " + why);
  }
  bytes.resize(static_cast<size_t>(size));
  base::WriteFileAtomic(path, bytes);
}

Image LoadPng(const std::string& path) {
  base::CheckReadableFile(path);
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str()))
    throw base::InputError(path, std::string("cannot read PNG: ") + png.message);
  png.format = PNG_FORMAT_RGB;
  Image image;
  image.width = static_cast<int>(png.width);
  image.height = static_cast<int>(png.height);
  image.rgb.resize(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, image.rgb.data(), 0, nullptr)) {
    const std::string why = png.message;
    png_image_free(&png);
    throw base::InputError(path, "cannot read PNG: " + why);
  }
  return image;
}

}  // namespace graspsim::sim
