#pragma once
/// Off-screen rendering with OSMesa (software OpenGL, no display, no X
/// server): shaded triangle meshes, point clouds, spheres and arrows seen by a
/// pinhole camera; colour, metric depth and per-pixel item labels read back.
/// Serves the virtual depth sensors (sim/depth_sensor.h) and PNG snapshots.
/// No GL header is included here.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/cloud.h"
#include "sim/mesh.h"

namespace graspsim::sim {

/// The off-screen GL context could not be created or bound (an environment
/// problem, not bad input). what() is one line.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Pinhole camera in the optical convention of docs/design.md §2: +z along the
/// view direction, +x right, +y down. Pixel (u, v) is column u from the left,
/// row v from the top, and its centre has image coordinates (u, v), so
/// p_C = z * ((u - cx) / fx, (v - cy) / fy, 1) back-projects pixel centres
/// exactly (the principal point of a centred camera is ((w-1)/2, (h-1)/2)).
struct Camera {
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  ///< optical frame C in world W
  int width = 640;                                         ///< pixels
  int height = 480;                                        ///< pixels
  double fx = 500.0;                                       ///< focal length, pixels
  double fy = 500.0;                                       ///< focal length, pixels
  double cx = 319.5;                                       ///< principal point, pixels
  double cy = 239.5;                                       ///< principal point, pixels
  double near_m = 0.05;                                    ///< near clipping distance along +z, m
  double far_m = 20.0;                                     ///< far clipping distance along +z, m
};

/// Camera with a centred principal point and the given vertical field of view.
Camera MakeCamera(const Eigen::Isometry3d& X_WC, int width, int height, double vertical_fov_deg = 45.0);

/// Optical frame at `eye_W` looking at `target_W`, image "up" as close to
/// `up_W` as possible. Throws InputError when eye == target or up is parallel
/// to the view direction.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye_W, const Eigen::Vector3d& target_W,
                         const Eigen::Vector3d& up_W = Eigen::Vector3d::UnitZ());

/// Camera looking along `view_dir_W` that frames the whole box (its bounding
/// sphere fills about 90 % of the smaller image side), near/far set around it.
Camera FramingCamera(const Eigen::AlignedBox3d& box_W, int width, int height,
                     const Eigen::Vector3d& view_dir_W = Eigen::Vector3d(-1.0, 0.8, -0.6),
                     const Eigen::Vector3d& up_W = Eigen::Vector3d::UnitZ(), double vertical_fov_deg = 40.0);

/// Image coordinates (u, v) of a world point (may lie outside the image);
/// `depth_m` receives its z in the camera frame when not null.
Eigen::Vector2d ProjectToPixel(const Camera& camera, const Eigen::Vector3d& p_W, double* depth_m = nullptr);

/// 8-bit RGB image, rows top to bottom, 3 bytes per pixel.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  ///< size 3 * width * height
  const uint8_t* at(int u, int v) const { return &rgb[3 * (static_cast<size_t>(v) * width + u)]; }
};

/// Depth and labels of one frame, row-major, top row first.
struct DepthFrame {
  int width = 0;
  int height = 0;
  /// z of the visible surface in the camera frame (m, along +z, not the ray
  /// length); +infinity where nothing was drawn
  std::vector<float> depth_m;
  /// label of the item seen at each pixel (as given to AddMesh etc.), -1 where
  /// nothing or an unlabelled item was drawn
  std::vector<int> labels;
};

/// One OSMesa context, created once and reused for any number of frames (and
/// any image size). Items are given in the world frame W and kept until
/// Clear(). Not thread-safe; one renderer per thread. Rendering is
/// deterministic (rasterisation does not depend on llvmpipe's threads).
class Renderer {
 public:
  /// Creates the GL context with an initial image size. Throws InputError for
  /// a size outside 1..8192 and RenderError when no off-screen GL context is
  /// available.
  Renderer(int width = 640, int height = 480);
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Removes every item.
  void Clear();
  /// Background colour of colour renders (components in [0, 1]); default white.
  void SetBackground(const Eigen::Vector3f& rgb);

  /// A mesh given in its frame O placed at X_WO, flat shaded in `rgb`
  /// (components in [0, 1]). `label` (>= 0, or -1 for none) appears in the
  /// label buffer wherever the mesh is visible. Throws InputError for a mesh
  /// without triangles.
  void AddMesh(const TriangleMesh& mesh_O, const Eigen::Isometry3d& X_WO, const Eigen::Vector3f& rgb, int label = -1);
  /// Points of a cloud in frame C placed at X_WC, drawn as square splats of
  /// `point_size_px` pixels in one colour: shaded when the cloud has normals,
  /// unlit otherwise (shaded points facing away from the camera are not drawn
  /// in colour renders). Non-finite points are skipped.
  void AddPoints(const base::PointCloud& cloud_C, const Eigen::Isometry3d& X_WC, const Eigen::Vector3f& rgb,
                 float point_size_px = 3.0f, int label = -1);
  /// A smooth-shaded sphere (e.g. a grasp point), metres.
  void AddSphere(const Eigen::Vector3d& center_W, double radius_m, const Eigen::Vector3f& rgb, int label = -1);
  /// An arrow from `from_W` to `to_W` (tip): a cylinder shaft of the given
  /// radius and a cone head (e.g. a force direction). Ignored when from == to.
  void AddArrow(const Eigen::Vector3d& from_W, const Eigen::Vector3d& to_W, double shaft_radius_m,
                const Eigen::Vector3f& rgb, int label = -1);

  /// Number of items added since the last Clear().
  size_t item_count() const;
  /// Bounding box of everything added (world frame); empty when nothing.
  Eigen::AlignedBox3d Bounds() const;

  /// Shaded colour image (headlight at the camera, ambient 0.3, diffuse 0.7).
  /// Throws InputError for a camera with a bad size or intrinsics.
  Image RenderColor(const Camera& camera);
  /// Metric z depth per pixel (see DepthFrame::depth_m), linearised exactly
  /// from the GL depth buffer with the camera's near/far planes.
  std::vector<float> RenderDepth(const Camera& camera);
  /// Depth and the label of the visible item per pixel, in one pass.
  DepthFrame RenderDepthAndLabels(const Camera& camera);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes an 8-bit RGB PNG atomically. Throws InputError naming the file for
/// an empty image or an unwritable path (nothing is left behind).
void SavePng(const std::string& path, const Image& image);
/// Reads a PNG as 8-bit RGB (for tests and tools). Throws InputError naming
/// the file when it cannot be read.
Image LoadPng(const std::string& path);

}  // namespace graspsim::sim
