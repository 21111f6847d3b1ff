#pragma once
// Sphere rasteriser: exact ray-sphere depth per sample (orthographic or perspective),
// a depth buffer, Lambert + Blinn-Phong shading, and supersampled anti-aliasing.
// The picture depends only on the inputs, never on the thread count: every sample
// row belongs to one fixed band, drawn front to back in an order fixed by the scene
// (nearest point, then index), and a tie in depth goes to the sphere drawn first.
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "render/colour.hpp"
#include "render/image.hpp"

namespace cairn::render {

using Vec3 = Eigen::Vector3d;

enum class Projection { orthographic, perspective };

// Screen x = forward x up points right, screen y = up, depth along forward.
struct Camera {
  Vec3 target_m = Vec3::Zero();     // world point at the picture's centre
  Vec3 forward = -Vec3::UnitZ();    // unit viewing direction (into the screen)
  Vec3 up = Vec3::UnitY();          // unit, perpendicular to forward
  double half_height_m = 1.0;       // half the visible height in the plane through target_m
  Projection projection = Projection::orthographic;
  double distance_m = 0.0;          // perspective: eye = target - forward * distance (> 0)
  Vec3 right() const { return forward.cross(up); }
};

struct SphereSet {
  std::vector<Vec3> centre_m;
  std::vector<double> radius_m;
  std::vector<Colour> colour;
  std::size_t size() const { return centre_m.size(); }
};

struct RasterSettings {
  int width = 1600, height = 1200;   // pixels
  int supersample = 2;               // samples per pixel = supersample^2 (1 to 4)
  Rgb background{12, 12, 20};
  double ambient = 0.22;             // light = ambient + diffuse (n.l) + specular (n.h)^shininess
  double diffuse = 0.78;
  double specular = 0.18;
  double shininess = 40.0;
};

// Throws cairn::Error for a bad camera (non-unit or non-orthogonal axes, non-positive
// size, perspective without distance) or bad settings, or mismatched sphere arrays.
void validate(const Camera& camera, const RasterSettings& settings);

Image render_spheres(const SphereSet& spheres, const Camera& camera, const RasterSettings& settings);

// Where a world point lands on the picture, in pixels from the top-left corner (the
// centre of pixel (i, j) is (i + 0.5, j + 0.5)); for a perspective camera, only for
// points in front of the eye.
Eigen::Vector2d project_to_pixels(const Vec3& point_m, const Camera& camera, int width, int height);

}  // namespace cairn::render
