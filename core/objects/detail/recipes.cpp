// One recipe per GRAB object. Units: centimetres; y up; the object rests on y = 0 (the fit to
// the catalog size moves and scales it exactly anyway); the handle, if any, points to +x.
// Shapes follow the real GRAB objects' proportions (docs/objects.md); details that a hand
// touches (handles, grips, buttons) are modelled, decoration is not.
#include "objects/detail/recipes.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>

#include "io/mesh_query.h"
#include "objects/detail/sdf.h"
#include "objects/detail/shapes.h"

namespace imos::objects::detail {
namespace {

using io::TriMesh;
using Profile = std::vector<Vec2>;

// ---- helpers --------------------------------------------------------------------------------

void add(Profile* p, const Profile& more) { p->insert(p->end(), more.begin(), more.end()); }

// Points (x, y) of an ellipse centred at c, counter-clockwise.
Profile ellipse_poly(const Vec2& c, double a, double b, int n = 48) {
  Profile out;
  for (int k = 0; k < n; ++k) {
    const double t = 2 * M_PI * k / n;
    out.emplace_back(c.x() + a * std::cos(t), c.y() + b * std::sin(t));
  }
  return out;
}

// Points of an elliptic arc centred at c with radii (a, b), angles in degrees.
Profile ellipse_arc(const Vec2& c, double a, double b, double deg0, double deg1, int n) {
  Profile out;
  for (int k = 0; k <= n; ++k) {
    const double t = (deg0 + (deg1 - deg0) * k / n) * M_PI / 180;
    out.emplace_back(c.x() + a * std::cos(t), c.y() + b * std::sin(t));
  }
  return out;
}

// 2D rounded rectangle distance.
double sd_rect(const Vec2& p, const Vec2& half, double round) {
  const Vec2 q = p.cwiseAbs() - half + Vec2::Constant(round);
  return q.cwiseMax(0.0).norm() + std::min(std::max(q.x(), q.y()), 0.0) - round;
}

// An (x, z) polygon extruded along y: centred at height y, thickness 2 * half.
Sdf extrude_xz(const Profile& poly, double y, double half, double round = 0) {
  return transform(extrude(poly, half, round), translate(Vec3(0, y, 0)) * rot_x(90));
}

Sdf custom(std::function<double(const Vec3&)> f, const Vec3& lo, const Vec3& hi) {
  return {std::move(f), Eigen::AlignedBox3d(lo, hi)};
}

// Contours an SDF recipe. The cell sizes are chosen per object so that the thinnest part
// (a knife blade, a glasses temple) spans at least two cells and the mesh stays below about
// 70k vertices.
TriMesh solid(const Sdf& s, const Vec3& cell) { return contour(s, cell); }
TriMesh solid(const Sdf& s, double h) { return solid(s, Vec3::Constant(h)); }

TriMesh lathe(const Profile& p, double max_len = 0.25, int segments = 96) {
  return lathe_mesh(densify(p, max_len), segments);
}

// ---- primitives -------------------------------------------------------------------------------

TriMesh cube(double s) { return box_mesh(Vec3::Constant(s), 16); }
TriMesh ball(double d) { return icosphere_mesh(d / 2, 4); }
TriMesh cyl(double d, double h) {
  return lathe({{0, 0}, {d / 2, 0}, {d / 2, h}, {0, h}}, std::min(0.5, d / 8));
}
TriMesh pyramid(double s) { return pyramid_mesh(s, s, 16); }
TriMesh ring(double outer, double tube_d) {
  return torus_mesh(outer / 2 - tube_d / 2, tube_d / 2, 96, 32);
}

// ---- surfaces of revolution ------------------------------------------------------------------

TriMesh cup() {
  Profile p = {{0, 0}, {3.2, 0}, {3.35, 0.05}, {3.42, 0.18}, {4.0, 9.85}};
  add(&p, arc({3.82, 9.85}, 0.18, 0, M_PI, 8));
  add(&p, {{3.1, 0.9}, {2.95, 0.7}, {2.7, 0.62}, {0, 0.6}});
  return lathe(p);
}

TriMesh wineglass() {
  Profile p = {{0, 0},     {3.45, 0},  {3.6, 0.08}, {3.6, 0.2}, {3.3, 0.32}, {1.5, 0.45},
               {0.6, 0.7}, {0.32, 1.2}, {0.3, 2.0},  {0.3, 8.4}, {0.4, 9.0},  {0.6, 9.35}};
  add(&p, ellipse_arc({0, 14.0}, 3.75, 4.6, -75, 0, 24));
  add(&p, {{3.5, 20.0}, {3.38, 20.0}, {3.6, 14.0}});
  add(&p, ellipse_arc({0, 14.0}, 3.6, 4.35, 0, -90, 24));
  p.back().x() = 0;
  return lathe(p, 0.25, 96);
}

TriMesh waterbottle() {
  Profile p = {{0, 0},     {2.9, 0},   {3.3, 0.15}, {3.5, 0.6}, {3.5, 5.5},  {3.3, 6.0},
               {3.2, 6.6}, {3.2, 8.4}, {3.3, 9.0},  {3.5, 9.5}, {3.5, 14.5}};
  add(&p, ellipse_arc({1.3, 14.5}, 2.2, 3.5, 0, 90, 16));
  add(&p, {{1.55, 18.2}, {1.55, 18.5}, {1.4, 18.6}, {1.6, 18.7}, {1.6, 20.8}, {1.5, 21.0},
           {0, 21.0}});
  return lathe(p);
}

TriMesh bowl() {
  Profile p = {{0, 0}, {3.4, 0}, {3.7, 0.1}, {3.8, 0.5}, {3.8, 0.7}, {4.0, 0.9}};
  add(&p, ellipse_arc({0, 7.0}, 8.0, 6.1, -59, 0, 32));
  add(&p, arc({7.8, 7.0}, 0.2, 0, M_PI, 8));
  add(&p, ellipse_arc({0, 7.0}, 7.6, 5.9, 0, -90, 32));
  p.back().x() = 0;
  return lathe(p, 0.3, 128);
}

TriMesh lightbulb() {
  Profile p = {{0, 0}, {0.55, 0}, {0.6, 0.15}, {0.7, 0.35}, {1.05, 0.45}, {1.15, 0.6}};
  // The screw thread, as rings (a lathe cannot twist).
  for (double y = 0.7; y <= 3.2; y += 0.05) {
    p.emplace_back(1.32 + 0.1 * std::sin(2 * M_PI * (y - 0.7) / 0.55), y);
  }
  add(&p, {{1.5, 3.3}, {1.55, 3.6}, {1.5, 3.9}, {1.7, 4.4}, {2.0, 5.0}});
  add(&p, ellipse_arc({0, 8.0}, 3.0, 3.0, -45, 90, 40));
  p.back().x() = 0;
  return lathe(p, 0.2, 96);
}

TriMesh apple() {
  Profile p;
  const int n = 80;
  for (int i = 0; i <= n; ++i) {
    const double phi = -M_PI / 2 + M_PI * i / n;
    const double r = 4.0 * std::cos(phi) * (1 + 0.08 * std::sin(phi));
    double y = 3.8 + 3.75 * std::sin(phi);
    const double dimple = std::exp(-(r / 1.1) * (r / 1.1));
    y += phi < 0 ? 0.6 * dimple : -0.7 * dimple;
    if (i > 0 && i < n && r < 0.25) continue;  // the stem replaces the top pole
    if (i == 0) p.emplace_back(0, y);
    if (i > 0 && i < n) p.emplace_back(r, y);
    if (i == n) {
      // Stem: a thin rod on the axis.
      const double y_top = p.back().y();
      add(&p, {{0.22, y_top}, {0.2, 7.9}, {0.17, 8.05}, {0, 8.08}});
    }
  }
  return lathe(p, 0.25, 96);
}

TriMesh doorknob() {
  Profile p = {{0, 0},     {3.4, 0},     {3.5, 0.1},  {3.5, 0.5},  {3.3, 0.75}, {2.5, 0.95},
               {1.2, 1.1}, {0.9, 1.35},  {0.85, 3.4}, {1.1, 3.8},  {1.6, 4.1}};
  add(&p, ellipse_arc({0, 5.8}, 3.0, 2.2, -50, 90, 32));
  p.back().x() = 0;
  return lathe(p, 0.2, 96);
}

// ---- composed objects (signed distance unions) -----------------------------------------------

TriMesh flashlight() {
  // Along y from the tail (0) to the head (18), then laid along x with the tail (the grip) +x.
  Profile p = {{0, 0}, {1.3, 0}, {1.5, 0.15}, {1.6, 0.4}, {1.6, 1.6}, {1.45, 1.8}};
  for (int k = 0; k < 7; ++k) {
    const double y = 2.5 + k * 1.0;
    add(&p, {{1.45, y}, {1.6, y + 0.12}, {1.6, y + 0.5}, {1.45, y + 0.62}});
  }
  add(&p, {{1.45, 11.0}, {1.5, 11.5}, {1.9, 14.5}, {2.0, 15.0}, {2.0, 17.85}, {1.9, 18.0},
           {1.75, 18.0}, {1.7, 17.85}, {0, 17.85}});
  const Sdf body = revolve(p);
  const Sdf button = box(Vec3(1.5, 10.3, 0), Vec3(0.25, 0.5, 0.35), 0.15);
  return solid(transform(unite({body, button}), rot_z(90)), 0.1);
}

TriMesh flute() {
  // Along y (foot 0 to crown 32), laid along x; the tone holes face up.
  Profile p = {{0, 0}, {1.05, 0}, {1.1, 0.1}, {1.1, 0.6}, {1.0, 0.8}, {1.0, 8.7}, {1.15, 8.9},
               {1.15, 9.6}, {1.0, 9.8}, {1.0, 23.7}, {1.15, 23.9}, {1.15, 24.6}, {1.0, 24.8},
               {1.0, 30.8}, {1.2, 31.0}, {1.3, 31.3}, {1.3, 31.85}, {1.15, 32.0}, {0, 32.0}};
  std::vector<Sdf> holes;
  for (double y : {3.0, 5.0, 7.0, 12.0, 14.2, 16.4, 18.6}) {
    holes.push_back(cylinder(Vec3(0.55, y, 0), Vec3(1.6, y, 0), 0.33));
  }
  holes.push_back(ellipsoid(Vec3(1.32, 27.5, 0), Vec3(0.5, 0.45, 0.35)));
  const Sdf lip = ellipsoid(Vec3(0.95, 27.5, 0), Vec3(0.35, 1.2, 0.9));
  const Sdf body = subtract(unite({revolve(p), lip}), unite(holes));
  return solid(transform(body, rot_z(90)), 0.1);
}

TriMesh mug() {
  // Outer solid and cavity are separate so that the handle is cut off inside.
  const Profile outer = {{0, 0}, {3.7, 0}, {3.9, 0.08}, {4.0, 0.3}, {4.0, 9.5}, {0, 9.5}};
  const Profile cavity = {{0, 0.7}, {3.3, 0.7}, {3.55, 0.9}, {3.6, 1.2}, {3.6, 10.5}, {0, 10.5}};
  const Sdf handle = arc_tube(Vec3(3.6, 5.0, 0), 3.3, 0.55, -80 * M_PI / 180, 80 * M_PI / 180);
  // Round the lip: the top edge of the wall is a torus.
  const Sdf lip = torus(Vec3(0, 9.5, 0), 3.8, 0.2);
  const Sdf body = unite({revolve(outer), handle, lip});
  return solid(subtract(body, revolve(cavity)), 0.155);
}

TriMesh hammer() {
  // Lying on its side: the handle along x (grip end +x), the head along z, thickness along y.
  const double y = 1.4;
  const Profile head_outline = {{-14.2, -2.0}, {-11.8, -2.0}, {-11.8, 2.0},  {-11.6, 3.0},
                                {-11.0, 4.3},  {-10.3, 5.5},  {-10.8, 5.6},  {-11.9, 4.7},
                                {-12.6, 3.9},  {-13.4, 3.4},  {-14.2, 2.9}};
  const Sdf head = extrude_xz(head_outline, y, 1.25, 0.3);
  const Sdf face = cylinder(Vec3(-13.0, y, -5.5), Vec3(-13.0, y, -1.8), 1.35, 0.25);
  const Sdf neck = box(Vec3(-13.0, y, -1.9), Vec3(1.3, 1.3, 0.5), 0.2);
  const Sdf handle = tapered_capsule(Vec3(-12.5, y, 0), Vec3(15.0, y, 0), 0.95, 1.35);
  return solid(unite({head, face, neck, handle}), 0.12);
}

TriMesh knife() {
  // Lying flat: handle +x, blade -x, the blade's width along z.
  const double y = 0.8;
  Profile outline = {{2.6, 1.2}, {-8.5, 1.2}, {-10.2, 0.8}, {-11.2, 0.2}, {-11.5, -0.25},
                     {-10.5, -1.0}, {-8.0, -1.45}, {2.6, -1.45}};
  const Sdf blade_sdf = extrude_xz(outline, y, 0.13, 0.06);
  const Sdf bolster = box(Vec3(2.9, y, -0.1), Vec3(0.35, 0.55, 1.35), 0.15);
  const Sdf handle = box(Vec3(7.2, y, -0.1), Vec3(4.3, 0.8, 1.15), 0.6);
  return solid(unite({blade_sdf, bolster, handle}), Vec3(0.12, 0.05, 0.12));
}

TriMesh camera() {
  // The lens looks along +z; the photographer's right grip is at -x.
  const Sdf body = box(Vec3(0, 3.25, -1.2), Vec3(6.0, 3.25, 1.8), 0.45);
  const Sdf lens = cylinder(Vec3(0.6, 3.1, 0.3), Vec3(0.6, 3.1, 3.0), 2.1, 0.15);
  const Sdf lens_ring = cylinder(Vec3(0.6, 3.1, 0.3), Vec3(0.6, 3.1, 1.4), 2.3, 0.15);
  const Sdf glass = cylinder(Vec3(0.6, 3.1, 2.75), Vec3(0.6, 3.1, 3.5), 1.6);
  const Sdf hump = box(Vec3(0.6, 6.6, -1.2), Vec3(1.6, 0.5, 1.4), 0.25);
  const Sdf button = cylinder(Vec3(-4.2, 6.3, -0.9), Vec3(-4.2, 6.85, -0.9), 0.5, 0.1);
  const Sdf dial = cylinder(Vec3(3.8, 6.3, -1.4), Vec3(3.8, 6.8, -1.4), 0.9, 0.1);
  const Sdf grip = box(Vec3(-4.7, 3.1, 0.7), Vec3(1.1, 2.9, 0.5), 0.45);
  return solid(subtract(unite({body, lens, lens_ring, hump, button, dial, grip}), glass), 0.15);
}

TriMesh phone() {
  const Sdf slab = box(Vec3(0, 0.5, 0), Vec3(3.5, 0.5, 7.0), 0.45);
  // A shallow screen bezel step and a camera bump on the back make the two sides differ.
  const Sdf screen = box(Vec3(0, 1.02, 0.0), Vec3(3.1, 0.12, 6.4), 0.05);
  const Sdf bump = box(Vec3(-2.0, 0.1, -5.6), Vec3(0.9, 0.12, 0.9), 0.1);
  return solid(subtract(unite({slab, bump}), screen), Vec3(0.12, 0.06, 0.12));
}

TriMesh binoculars() {
  // Lying flat, eyepieces towards -z, objectives +z.
  const double y = 2.5;
  std::vector<Sdf> parts;
  std::vector<Sdf> recesses;
  for (double sx : {-1.0, 1.0}) {
    const double x = 3.5 * sx;
    parts.push_back(cylinder(Vec3(x, y, -5.0), Vec3(x, y, 5.0), 2.2, 0.3));
    parts.push_back(cylinder(Vec3(x, y, 4.0), Vec3(x, y, 8.0), 2.5, 0.3));
    parts.push_back(cylinder(Vec3(x, y, -8.0), Vec3(x, y, -4.5), 1.5, 0.3));
    recesses.push_back(cylinder(Vec3(x, y, 7.6), Vec3(x, y, 8.6), 2.0));
    recesses.push_back(cylinder(Vec3(x, y, -8.6), Vec3(x, y, -7.7), 1.0));
  }
  parts.push_back(cylinder(Vec3(0, y, -4.0), Vec3(0, y, 3.0), 1.0));
  parts.push_back(cylinder(Vec3(-0.8, y, -3.5), Vec3(0.8, y, -3.5), 1.25, 0.2));
  return solid(subtract(unite(parts), unite(recesses)), 0.16);
}

TriMesh headphones() {
  // Standing on its ear cups, the headband up; ears at +-x.
  std::vector<Sdf> parts;
  for (double sx : {-1.0, 1.0}) {
    // Cup (outside) and cushion (inside), both discs facing x.
    parts.push_back(cylinder(Vec3(sx * 8.5, 4.5, 0), Vec3(sx * 6.4, 4.5, 0), 3.9, 0.8));
    parts.push_back(cylinder(Vec3(sx * 6.6, 4.5, 0), Vec3(sx * 5.6, 4.5, 0), 3.5, 0.5));
    // Yoke and slider up to the band.
    parts.push_back(capsule(Vec3(sx * 7.4, 8.0, 0), Vec3(sx * 7.4, 10.3, 0), 0.45));
  }
  const double cy = 10.0, R = 7.4;
  const Sdf band = custom(
      [cy, R](const Vec3& p) {
        const Vec2 q(std::hypot(p.x(), p.y() - cy) - R, p.z());
        const double d = sd_rect(q, Vec2(0.35, 1.5), 0.3);
        return std::max(d, cy - p.y());
      },
      Vec3(-R - 0.5, cy, -1.6), Vec3(R + 0.5, cy + R + 0.5, 1.6));
  parts.push_back(band);
  return solid(unite(parts), 0.14);
}

TriMesh fryingpan() {
  // Pan centred at x = -10, handle along +x.
  const Vec3 c(-10, 0, 0);
  const Profile outer = {{0, 0}, {9.3, 0}, {9.7, 0.15}, {9.9, 0.5}, {12.5, 4.5}, {0, 4.5}};
  const Profile cavity = {{0, 0.6}, {9.2, 0.6}, {9.45, 0.8}, {11.95, 4.5}, {11.95, 6.0}, {0, 6.0}};
  const Sdf lip = torus(Vec3(0, 4.5, 0), 12.22, 0.28);
  Sdf pan = subtract(unite({revolve(outer), lip}), revolve(cavity));
  pan = transform(pan, translate(c));
  const Sdf handle = tapered_capsule(Vec3(1.8, 3.8, 0), Vec3(22.0, 3.9, 0), 0.8, 1.1);
  const Sdf plate = box(Vec3(2.2, 3.0, 0), Vec3(0.8, 1.2, 1.2), 0.4);
  const Sdf hole = cylinder(Vec3(20.7, 2.0, 0), Vec3(20.7, 6.0, 0), 0.45);
  return solid(subtract(unite({pan, handle, plate}), hole), 0.22);
}

TriMesh toothbrush() {
  // Lying on its back, bristles up; head at -x, handle end +x.
  const Sdf handle = box(Vec3(1.8, 0.6, 0), Vec3(7.7, 0.55, 0.7), 0.5);
  const Sdf neck = tapered_capsule(Vec3(-6.2, 0.55, 0), Vec3(-7.6, 0.5, 0), 0.5, 0.33);
  const Sdf head = box(Vec3(-8.3, 0.45, 0), Vec3(1.2, 0.3, 0.55), 0.25);
  const Sdf bristles = box(Vec3(-8.25, 1.3, 0), Vec3(1.05, 0.65, 0.48), 0.12);
  const Sdf grip = ellipsoid(Vec3(3.5, 0.6, 0), Vec3(2.2, 0.62, 0.78));
  return solid(unite({handle, neck, head, bristles, grip}), 0.07);
}

TriMesh toothpaste() {
  // A tube along x: crimped flat end at -x, round shoulder and cap at +x.
  const double cy = 1.75, x0 = -8.6, x1 = 5.0;
  const Sdf tube = custom(
      [=](const Vec3& p) {
        const double t = std::clamp((p.x() - x0) / (x1 - x0), 0.0, 1.0);
        const double s = std::sin(t * M_PI / 2);  // flat at x0, round at x1
        const double a = 0.15 + (1.75 - 0.15) * s;   // half thickness (y)
        const double b = 2.5 + (1.85 - 2.5) * s;     // half width (z)
        const Vec2 q(p.y() - cy, p.z());
        // Ellipse bound as in ellipsoid().
        const double k0 = Vec2(q.x() / a, q.y() / b).norm();
        const double k1 = Vec2(q.x() / (a * a), q.y() / (b * b)).norm();
        const double d = k1 > 0 ? k0 * (k0 - 1) / k1 : -std::min(a, b);
        return std::max({d, x0 - p.x(), p.x() - (x1 + 1.0)});
      },
      Vec3(x0, 0, -2.5), Vec3(x1 + 1.0, 3.5, 2.5));
  const Sdf shoulder = sphere(Vec3(x1, cy, 0), 1.75);
  const Sdf crimp = box(Vec3(x0 - 0.3, cy, 0), Vec3(0.45, 0.17, 2.5), 0.1);
  const Sdf neck = cylinder(Vec3(x1 + 1.0, cy, 0), Vec3(x1 + 2.6, cy, 0), 0.75);
  const Sdf cap = cylinder(Vec3(x1 + 2.2, cy, 0), Vec3(x1 + 3.9, cy, 0), 1.05, 0.15);
  const Sdf body = intersect(unite({tube, shoulder}),
                             box(Vec3(-1.8, cy, 0), Vec3(x1 + 1.0 + 1.8, 2.0, 3.0)));
  return solid(unite({body, crimp, neck, cap}), 0.1);
}

TriMesh stapler() {
  // Hinge at +x, nose at -x.
  const Sdf base = box(Vec3(0, 0.6, 0), Vec3(8.5, 0.6, 2.0), 0.5);
  const Sdf magazine = box(Vec3(0.4, 2.0, 0), Vec3(7.6, 0.45, 1.2), 0.25);
  const Sdf arm = transform(box(Vec3(-0.2, 0, 0), Vec3(8.1, 1.35, 1.7), 0.9),
                            translate(Vec3(0, 3.75, 0)) * rot_z(-2.5));
  const Sdf hinge = cylinder(Vec3(7.2, 2.0, -1.8), Vec3(7.2, 2.0, 1.8), 1.6, 0.3);
  return solid(unite({base, magazine, arm, hinge}), 0.13);
}

TriMesh stamp() {
  const Sdf base = box(Vec3(0, 1.05, 0), Vec3(3.0, 0.75, 2.0), 0.3);
  const Sdf pad = box(Vec3(0, 0.2, 0), Vec3(2.85, 0.2, 1.85), 0.08);
  const Sdf neck = tapered_capsule(Vec3(0, 1.8, 0), Vec3(0, 5.2, 0), 1.0, 0.6);
  const Sdf knob = ellipsoid(Vec3(0, 6.35, 0), Vec3(1.55, 1.65, 1.55));
  return solid(smooth_unite({unite({base, pad}), neck, knob}, 0.4), 0.1);
}

TriMesh scissors() {
  // Lying flat: blades at -x, finger loops at +x.
  const double y = 0.6;
  const Profile blade = {{1.5, 0.0}, {1.5, 0.9}, {-1.0, 1.05}, {-10.0, 0.35}, {-10.2, 0.1}, {-1.0, -0.05}};
  auto mirrored = [](Profile p) {
    for (auto& v : p) v.y() = -v.y();
    std::reverse(p.begin(), p.end());
    return p;
  };
  const Sdf blade_a = transform(extrude_xz(blade, y - 0.14, 0.13, 0.05), rot_y(-4));
  const Sdf blade_b = transform(extrude_xz(mirrored(blade), y + 0.14, 0.13, 0.05), rot_y(4));
  std::vector<Sdf> parts = {blade_a, blade_b};
  for (double sz : {-1.0, 1.0}) {
    const Vec2 c(5.8, 2.0 * sz);
    const Sdf outer = extrude_xz(ellipse_poly(c, 3.0, 1.85), y, 0.45, 0.3);
    const Sdf inner = extrude_xz(ellipse_poly(c, 2.2, 1.15), y, 1.0);
    parts.push_back(subtract(outer, inner));
    parts.push_back(capsule(Vec3(0.8, y, 0.35 * sz), Vec3(3.2, y, 1.3 * sz), 0.42));
  }
  parts.push_back(cylinder(Vec3(0, y - 0.45, 0), Vec3(0, y + 0.45, 0), 0.45, 0.1));
  return solid(unite(parts), Vec3(0.1, 0.05, 0.1));
}

TriMesh mouse() {
  // Built with the buttons towards -z and the palm rest (the highest part) towards +z.
  const Sdf shell = smooth_unite({ellipsoid(Vec3(0, 0, 1.2), Vec3(3.0, 4.0, 4.2)),
                                  ellipsoid(Vec3(0, 0, -1.4), Vec3(2.7, 3.0, 4.2))},
                                 1.0);
  // Flat sole with a rounded edge: cut at y = r, then grow by r.
  const double r = 0.3;
  const Sdf above = custom([r](const Vec3& p) { return r - p.y(); }, Vec3(-4, r, -7), Vec3(4, 5, 7));
  const Sdf body = offset(intersect(offset(shell, -r), above), r);
  const Sdf groove = box(Vec3(0, 3.2, -3.6), Vec3(0.1, 1.4, 2.4));
  const Sdf wheel = cylinder(Vec3(-0.25, 2.6, -2.3), Vec3(0.25, 2.6, -2.3), 0.55, 0.1);
  // Turned so that the buttons face +z (the front in the contact sheet).
  return solid(transform(unite({subtract(body, groove), wheel}), rot_y(180)), 0.1);
}

TriMesh gamecontroller() {
  // The handles point back towards the player (+z).
  std::vector<Sdf> shell = {ellipsoid(Vec3(0, 3.0, -0.3), Vec3(5.4, 1.6, 3.2))};
  for (double sx : {-1.0, 1.0}) {
    shell.push_back(transform(ellipsoid(Vec3::Zero(), Vec3(2.1, 2.0, 3.6)),
                              translate(Vec3(sx * 4.8, 2.1, 1.9)) * rot_y(sx * 25)));
  }
  std::vector<Sdf> parts = {smooth_unite(shell, 1.0)};
  for (double sx : {-1.0, 1.0}) {  // thumbsticks
    parts.push_back(cylinder(Vec3(sx * 1.9, 3.8, 0.6), Vec3(sx * 1.9, 4.6, 0.6), 0.4));
    parts.push_back(cylinder(Vec3(sx * 1.9, 4.45, 0.6), Vec3(sx * 1.9, 4.85, 0.6), 0.7, 0.15));
  }
  // D-pad (left) and four buttons (right).
  parts.push_back(box(Vec3(-3.5, 4.1, -0.9), Vec3(0.75, 0.25, 0.25), 0.06));
  parts.push_back(box(Vec3(-3.5, 4.1, -0.9), Vec3(0.25, 0.25, 0.75), 0.06));
  for (const Vec2& o : {Vec2(0.7, 0), Vec2(-0.7, 0), Vec2(0, 0.7), Vec2(0, -0.7)}) {
    parts.push_back(sphere(Vec3(3.5 + o.x(), 4.0, -0.9 + o.y()), 0.35));
  }
  return solid(unite(parts), 0.11);
}

TriMesh eyeglasses() {
  // Standing open on the table: the front in the x-y plane at z = -7, temples along +z.
  const double zf = -7.0, yc = 2.1;
  std::vector<Sdf> parts;
  for (double sx : {-1.0, 1.0}) {
    const Vec2 c(3.25 * sx, yc);
    // Rim: a rounded-rectangle ring 0.25 thick, 0.4 deep.
    parts.push_back(custom(
        [c, zf](const Vec3& p) {
          const double d = std::abs(sd_rect(Vec2(p.x(), p.y()) - c, Vec2(2.75, 1.95), 1.2)) - 0.14;
          const Vec2 w(d, std::abs(p.z() - zf) - 0.2);
          return std::min(std::max(w.x(), w.y()), 0.0) + w.cwiseMax(0.0).norm();
        },
        Vec3(c.x() - 3.0, c.y() - 2.2, zf - 0.3), Vec3(c.x() + 3.0, c.y() + 2.2, zf + 0.3)));
    // Lens: a thin plate inside the rim.
    parts.push_back(custom(
        [c, zf](const Vec3& p) {
          const double d = sd_rect(Vec2(p.x(), p.y()) - c, Vec2(2.7, 1.9), 1.15);
          const Vec2 w(d, std::abs(p.z() - zf) - 0.08);
          return std::min(std::max(w.x(), w.y()), 0.0) + w.cwiseMax(0.0).norm();
        },
        Vec3(c.x() - 2.8, c.y() - 2.0, zf - 0.1), Vec3(c.x() + 2.8, c.y() + 2.0, zf + 0.1)));
    // Hinge and temple, ending in a bend down to the table.
    const double xt = 6.75 * sx;
    parts.push_back(box(Vec3(6.3 * sx, yc + 1.1, zf + 0.15), Vec3(0.45, 0.3, 0.35), 0.1));
    parts.push_back(capsule(Vec3(xt, yc + 1.1, zf + 0.3), Vec3(xt, yc + 1.2, 5.6), 0.17));
    parts.push_back(capsule(Vec3(xt, yc + 1.2, 5.6), Vec3(xt, 0.2, 7.7), 0.17));
  }
  // Bridge and nose pads.
  parts.push_back(arc_tube(Vec3(0, yc + 0.6, zf), 0.9, 0.16, 20 * M_PI / 180, 160 * M_PI / 180));
  return solid(unite(parts), 0.075);
}

TriMesh alarmclock() {
  // Face towards -z.
  const double cy = 5.3;
  std::vector<Sdf> parts;
  parts.push_back(cylinder(Vec3(0, cy, -1.9), Vec3(0, cy, 1.9), 4.3, 0.6));
  for (double sx : {-1.0, 1.0}) {
    parts.push_back(intersect(sphere(Vec3(sx * 2.7, cy + 3.7, 0), 1.75),
                              box(Vec3(sx * 2.7, cy + 4.5, 0), Vec3(2, 1.3, 2))));
    parts.push_back(capsule(Vec3(sx * 2.5, cy + 3.6, 0), Vec3(sx * 1.6, cy + 3.0, 0), 0.3));
    parts.push_back(tapered_capsule(Vec3(sx * 2.4, cy - 3.2, 0), Vec3(sx * 3.1, 0.35, sx * 0.0), 0.45, 0.35));
  }
  parts.push_back(capsule(Vec3(0, cy + 4.1, 0), Vec3(0, cy + 5.0, 0), 0.25));  // bell hammer
  const Sdf recess = cylinder(Vec3(0, cy, -2.5), Vec3(0, cy, -1.6), 3.6);
  Sdf body = subtract(unite(parts), recess);
  // Hands and centre pin on the recessed face.
  const Sdf hands = unite({box(Vec3(0, cy + 1.2, -1.65), Vec3(0.12, 1.3, 0.08)),
                           transform(box(Vec3(0, 0.9, 0), Vec3(0.12, 0.95, 0.08)),
                                     translate(Vec3(0, cy, -1.65)) * rot_z(-60)),
                           cylinder(Vec3(0, cy, -1.9), Vec3(0, cy, -1.5), 0.25)});
  // The feet splay front and back as well, for a stable stand.
  const Sdf feet = unite({tapered_capsule(Vec3(0, cy - 3.5, 0), Vec3(0, 0.35, -2.6), 0.4, 0.3),
                          tapered_capsule(Vec3(0, cy - 3.5, 0), Vec3(0, 0.35, 2.6), 0.4, 0.3)});
  return solid(unite({body, hands, feet}), 0.11);
}

TriMesh banana() {
  // A tapered tube along an arc in the x-y plane, stem end at +x.
  const Vec3 c(0, 16.0, 0);
  const double R = 16.0;
  std::vector<Sdf> parts;
  const int n = 16;
  auto point = [&](double t) {
    const double a = (-125 + 70 * t) * M_PI / 180;
    return Vec3(c.x() + R * std::cos(a), c.y() + R * std::sin(a), 0);
  };
  auto radius = [](double t) { return 0.35 + 1.65 * std::pow(std::sin(M_PI * t), 0.6); };
  for (int k = 0; k < n; ++k) {
    const double t0 = double(k) / n, t1 = double(k + 1) / n;
    parts.push_back(tapered_capsule(point(t0), point(t1), radius(t0), radius(t1)));
  }
  // Stem at the +x end and a small dark tip at -x.
  const Vec3 end = point(1.0), dir = (point(1.0) - point(0.97)).normalized();
  parts.push_back(cylinder(end, end + 1.6 * dir, 0.42, 0.1));
  parts.push_back(sphere(point(0.0), 0.42));
  return solid(unite(parts), 0.12);
}

TriMesh airplane() {
  // Nose at -x; wings along z.
  std::vector<Sdf> parts;
  parts.push_back(tapered_capsule(Vec3(-8.2, 3.0, 0), Vec3(1.0, 3.0, 0), 1.45, 1.5));
  parts.push_back(tapered_capsule(Vec3(1.0, 3.0, 0), Vec3(8.6, 3.35, 0), 1.5, 0.7));
  parts.push_back(extrude_xz({{-2.8, 0}, {2.3, -9.0}, {3.8, -9.0}, {3.2, 0}, {3.8, 9.0}, {2.3, 9.0}},
                             2.55, 0.28, 0.12));
  parts.push_back(extrude_xz({{6.6, 0}, {8.7, -3.4}, {9.7, -3.4}, {9.4, 0}, {9.7, 3.4}, {8.7, 3.4}},
                             3.4, 0.18, 0.08));
  parts.push_back(extrude({{6.0, 3.6}, {9.9, 3.6}, {9.9, 6.0}, {9.0, 6.0}}, 0.2, 0.08));
  // Landing gear: two main struts with wheels, one nose strut.
  for (double sz : {-1.0, 1.0}) {
    parts.push_back(capsule(Vec3(1.5, 2.3, 1.7 * sz), Vec3(1.5, 0.6, 1.9 * sz), 0.18));
    parts.push_back(cylinder(Vec3(1.5, 0.55, 1.65 * sz), Vec3(1.5, 0.55, 2.15 * sz), 0.55, 0.1));
  }
  parts.push_back(capsule(Vec3(-6.0, 2.0, 0), Vec3(-6.0, 0.6, 0), 0.16));
  parts.push_back(cylinder(Vec3(-6.0, 0.5, -0.25), Vec3(-6.0, 0.5, 0.25), 0.45, 0.1));
  // Cockpit canopy.
  parts.push_back(ellipsoid(Vec3(-5.2, 4.2, 0), Vec3(1.8, 0.7, 0.8)));
  return solid(unite(parts), 0.12);
}

TriMesh train() {
  // A toy steam locomotive: chimney and boiler at -x, cab at +x.
  std::vector<Sdf> parts;
  parts.push_back(box(Vec3(0, 1.9, 0), Vec3(8.9, 0.6, 2.6), 0.15));                 // chassis
  parts.push_back(cylinder(Vec3(-8.6, 4.6, 0), Vec3(2.3, 4.6, 0), 2.2, 0.2));         // boiler
  const Sdf cab = box(Vec3(5.3, 5.2, 0), Vec3(3.2, 2.8, 2.6), 0.2);
  const Sdf windows = unite({box(Vec3(5.3, 6.3, 0), Vec3(1.4, 0.9, 3.0), 0.2),
                             box(Vec3(5.3, 6.3, 0), Vec3(2.4, 0.9, 1.6), 0.2)});
  parts.push_back(subtract(cab, windows));
  parts.push_back(box(Vec3(5.3, 8.3, 0), Vec3(3.7, 0.3, 2.95), 0.15));               // roof
  parts.push_back(cylinder(Vec3(-6.6, 6.0, 0), Vec3(-6.6, 8.4, 0), 0.75));           // chimney
  parts.push_back(cylinder(Vec3(-6.6, 8.2, 0), Vec3(-6.6, 9.0, 0), 1.0, 0.15));
  parts.push_back(sphere(Vec3(-2.2, 6.6, 0), 1.0));                                  // dome
  parts.push_back(box(Vec3(-8.8, 1.6, 0), Vec3(0.25, 0.8, 2.9), 0.1));               // buffer beam
  for (double x : {-6.0, -2.4, 1.6, 5.8}) {
    const double r = x > 0 ? 1.4 : 1.2;
    for (double sz : {-1.0, 1.0}) {
      parts.push_back(cylinder(Vec3(x, r, 2.45 * sz), Vec3(x, r, 3.0 * sz), r, 0.12));
    }
  }
  return solid(unite(parts), 0.16);
}

TriMesh elephant() {
  // Trunk at -x.
  std::vector<Sdf> p;
  p.push_back(ellipsoid(Vec3(0.6, 6.0, 0), Vec3(4.8, 3.3, 3.0)));          // body
  p.push_back(sphere(Vec3(-4.3, 7.4, 0), 2.4));                            // head
  for (double sz : {-1.0, 1.0}) {
    p.push_back(transform(ellipsoid(Vec3::Zero(), Vec3(1.5, 2.3, 0.35)),
                          translate(Vec3(-3.2, 7.4, 2.3 * sz)) * rot_y(-25 * sz)));  // ears
    p.push_back(tapered_capsule(Vec3(-5.4, 6.1, 0.9 * sz), Vec3(-6.6, 5.4, 1.2 * sz), 0.3, 0.12));
    for (double x : {-2.4, 3.1}) {
      p.push_back(cylinder(Vec3(x, 0, 1.6 * sz), Vec3(x, 5.0, 1.6 * sz), 1.05, 0.35));  // legs
    }
  }
  // Trunk: tapered segments curling down.
  const Vec3 t[] = {{-6.0, 6.8, 0}, {-7.0, 5.0, 0}, {-7.1, 3.0, 0}, {-6.6, 1.6, 0}, {-5.8, 1.2, 0}};
  const double tr[] = {1.0, 0.8, 0.65, 0.55, 0.45};
  for (int k = 0; k < 4; ++k) p.push_back(tapered_capsule(t[k], t[k + 1], tr[k], tr[k + 1]));
  p.push_back(tapered_capsule(Vec3(5.2, 6.8, 0), Vec3(6.0, 4.6, 0), 0.25, 0.15));  // tail
  return solid(smooth_unite(p, 0.55), 0.15);
}

TriMesh hand() {
  // A hand sculpture lying palm down, fingers towards -x, the wrist at +x, thumb at +z.
  std::vector<Sdf> p;
  p.push_back(box(Vec3(1.2, 1.7, 0), Vec3(4.0, 1.2, 3.9), 1.1));              // palm
  p.push_back(box(Vec3(5.9, 1.8, 0.1), Vec3(2.0, 1.35, 2.6), 1.2));           // wrist
  // Fingers: index (+z) to little (-z); three phalanges each, curling down to the table.
  const double zs[] = {2.6, 0.85, -0.9, -2.6};
  const double len[] = {0.85, 0.92, 0.85, 0.68};
  const double rad[] = {0.85, 0.88, 0.82, 0.72};
  for (int f = 0; f < 4; ++f) {
    const double L = len[f], r = rad[f];
    const Vec3 k0(-2.6, 2.2, zs[f]);
    const Vec3 k1 = k0 + L * Vec3(-4.2, 0.3, -0.1 * zs[f]);
    const Vec3 k2 = k1 + L * Vec3(-2.6, -0.8, -0.05 * zs[f]);
    const Vec3 k3 = k2 + L * Vec3(-1.8, -1.2, 0);
    p.push_back(tapered_capsule(k0, k1, r, 0.92 * r));
    p.push_back(tapered_capsule(k1, k2, 0.92 * r, 0.84 * r));
    p.push_back(tapered_capsule(k2, k3, 0.84 * r, 0.76 * r));
  }
  // Thumb: out to +z and forward.
  p.push_back(tapered_capsule(Vec3(2.8, 1.7, 2.8), Vec3(0.2, 1.5, 4.2), 1.15, 0.95));
  p.push_back(tapered_capsule(Vec3(0.2, 1.5, 4.2), Vec3(-2.3, 1.3, 4.5), 0.95, 0.85));
  p.push_back(tapered_capsule(Vec3(-2.3, 1.3, 4.5), Vec3(-4.0, 1.0, 4.3), 0.85, 0.75));
  return solid(smooth_unite(p, 0.5), 0.13);
}

TriMesh watch() {
  // Standing on its closed strap (a loop around z), the face up.
  const double cy = 3.6;
  const Sdf strap = custom(
      [cy](const Vec3& p) {
        const double d = std::abs(sd_rect(Vec2(p.x(), p.y() - cy), Vec2(3.05, 3.4), 2.6)) - 0.2;
        const Vec2 w(d, std::abs(p.z()) - 1.1);
        return std::min(std::max(w.x(), w.y()), 0.0) + w.cwiseMax(0.0).norm() - 0.05;
      },
      Vec3(-3.3, cy - 3.7, -1.2), Vec3(3.3, cy + 3.7, 1.2));
  const Sdf case_ = cylinder(Vec3(0, 6.5, 0), Vec3(0, 7.45, 0), 2.0, 0.3);
  const Sdf crown = cylinder(Vec3(1.8, 7.0, 0), Vec3(2.45, 7.0, 0), 0.28, 0.06);
  const Sdf lugs = box(Vec3(0, 6.7, 0), Vec3(1.2, 0.35, 1.9), 0.15);
  const Sdf glass = cylinder(Vec3(0, 7.3, 0), Vec3(0, 7.6, 0), 1.65);
  const Sdf hands = unite({box(Vec3(0, 7.3, -0.6), Vec3(0.09, 0.07, 0.65)),
                           box(Vec3(0.45, 7.3, 0), Vec3(0.5, 0.07, 0.09))});
  return solid(unite({subtract(unite({strap, case_, crown, lugs}), glass), hands}), 0.075);
}

TriMesh piggybank() {
  // Snout at -x, tail at +x.
  std::vector<Sdf> p;
  p.push_back(ellipsoid(Vec3(0, 5.9, 0), Vec3(6.0, 4.6, 4.6)));
  p.push_back(cylinder(Vec3(-5.0, 5.6, 0), Vec3(-7.0, 5.6, 0), 1.7, 0.45));  // snout
  for (double sz : {-1.0, 1.0}) {
    p.push_back(tapered_capsule(Vec3(-3.4, 9.0, 1.9 * sz), Vec3(-4.0, 10.6, 2.2 * sz), 0.75, 0.2));
    for (double x : {-3.1, 3.1}) {
      p.push_back(cylinder(Vec3(x, 0, 2.3 * sz), Vec3(x, 3.0, 2.3 * sz), 1.1, 0.3));
    }
  }
  Sdf body = smooth_unite(p, 0.45);
  const Sdf tail = arc_tube(Vec3(6.4, 6.6, 0), 0.55, 0.2, -M_PI * 0.9, M_PI * 0.9);
  const Sdf nostrils = unite({cylinder(Vec3(-7.5, 5.6, 0.55), Vec3(-6.7, 5.6, 0.55), 0.3),
                              cylinder(Vec3(-7.5, 5.6, -0.55), Vec3(-6.7, 5.6, -0.55), 0.3)});
  const Sdf slot = box(Vec3(0.5, 10.5, 0), Vec3(1.6, 0.8, 0.22));
  return solid(subtract(unite({body, tail}), unite({nostrils, slot})), 0.15);
}

// ---- stand-ins for the real meshes (used when the package is missing) -----------------------

TriMesh duck_standin() {
  // Beak at -x.
  std::vector<Sdf> p = {ellipsoid(Vec3(0.8, 3.0, 0), Vec3(4.2, 3.0, 3.4)),
                        sphere(Vec3(-2.2, 6.6, 0), 2.5),
                        ellipsoid(Vec3(3.9, 4.6, 0), Vec3(1.1, 1.2, 1.4))};
  const Sdf beak = ellipsoid(Vec3(-4.2, 6.2, 0), Vec3(1.2, 0.5, 1.0));
  return solid(unite({smooth_unite(p, 0.8), beak}), 0.12);
}

TriMesh teapot_standin() {
  // Spout at -x, handle at +x.
  const Profile body_p = {{0, 0}, {3.8, 0}, {4.4, 0.4}};
  Profile p = body_p;
  add(&p, ellipse_arc({0, 4.0}, 6.25, 4.0, -40, 70, 24));
  add(&p, {{1.8, 8.3}, {0.5, 9.0}, {0.6, 9.4}, {0, 9.8}});
  const Sdf body = revolve(p);
  std::vector<Sdf> spout;
  const Vec3 s[] = {{-5.0, 2.8, 0}, {-7.3, 4.2, 0}, {-8.9, 6.4, 0}, {-10.2, 7.9, 0}};
  const double sr[] = {1.1, 0.75, 0.55, 0.5};
  for (int k = 0; k < 3; ++k) spout.push_back(tapered_capsule(s[k], s[k + 1], sr[k], sr[k + 1]));
  const Sdf handle = arc_tube(Vec3(5.9, 4.6, 0), 2.5, 0.45, -70 * M_PI / 180, 80 * M_PI / 180);
  return solid(unite({body, unite(spout), handle}), 0.14);
}

TriMesh bunny_standin() {
  // Facing -x (the npm bunny faces -x too).
  std::vector<Sdf> p = {ellipsoid(Vec3(1.3, 3.8, 0), Vec3(4.5, 3.8, 4.4)),
                        sphere(Vec3(-3.1, 6.5, 0), 2.4),
                        ellipsoid(Vec3(5.6, 2.9, 0), Vec3(0.9, 0.9, 0.9))};
  for (double sz : {-1.0, 1.0}) {
    p.push_back(transform(ellipsoid(Vec3::Zero(), Vec3(0.7, 2.6, 1.1)),
                          translate(Vec3(-1.8, 9.2, 0.9 * sz)) * rot_z(-25) * rot_x(-12 * sz)));
    p.push_back(ellipsoid(Vec3(-2.2, 0.9, 2.2 * sz), Vec3(1.9, 0.9, 1.0)));  // front feet
  }
  return solid(smooth_unite(p, 0.7), 0.12);
}

using Recipe = std::function<TriMesh()>;

const std::map<std::string, Recipe>& recipes() {
  static const std::map<std::string, Recipe> r = {
      {"airplane", airplane},
      {"alarmclock", alarmclock},
      {"apple", apple},
      {"banana", banana},
      {"binoculars", binoculars},
      {"bowl", bowl},
      {"camera", camera},
      {"cubelarge", [] { return cube(12); }},
      {"cubemedium", [] { return cube(8); }},
      {"cubesmall", [] { return cube(5); }},
      {"cup", cup},
      {"cylinderlarge", [] { return cyl(9, 17); }},
      {"cylindermedium", [] { return cyl(6, 13); }},
      {"cylindersmall", [] { return cyl(4, 10); }},
      {"doorknob", doorknob},
      {"duck", duck_standin},
      {"elephant", elephant},
      {"eyeglasses", eyeglasses},
      {"flashlight", flashlight},
      {"flute", flute},
      {"fryingpan", fryingpan},
      {"gamecontroller", gamecontroller},
      {"hammer", hammer},
      {"hand", hand},
      {"headphones", headphones},
      {"knife", knife},
      {"lightbulb", lightbulb},
      {"mouse", mouse},
      {"mug", mug},
      {"phone", phone},
      {"piggybank", piggybank},
      {"pyramidlarge", [] { return pyramid(12); }},
      {"pyramidmedium", [] { return pyramid(8); }},
      {"pyramidsmall", [] { return pyramid(5); }},
      {"scissors", scissors},
      {"spherelarge", [] { return ball(12); }},
      {"spheremedium", [] { return ball(8); }},
      {"spheresmall", [] { return ball(5); }},
      {"stamp", stamp},
      {"stanfordbunny", bunny_standin},
      {"stapler", stapler},
      {"teapot", teapot_standin},
      {"toothbrush", toothbrush},
      {"toothpaste", toothpaste},
      {"toruslarge", [] { return ring(20, 4); }},
      {"torusmedium", [] { return ring(14, 3); }},
      {"torussmall", [] { return ring(9, 2); }},
      {"train", train},
      {"watch", watch},
      {"waterbottle", waterbottle},
      {"wineglass", wineglass},
  };
  return r;
}

}  // namespace

bool has_recipe(const std::string& name) { return recipes().count(name) > 0; }

TriMesh procedural_mesh(const std::string& name) {
  const auto it = recipes().find(name);
  if (it == recipes().end()) throw std::invalid_argument("no procedural recipe for '" + name + "'");
  return it->second();
}

TriMesh union_of_shells(const TriMesh& mesh, double h, int smooth) {
  std::vector<Sdf> shells;
  for (TriMesh part : components(mesh)) {
    part = cap_holes(part);
    if (signed_volume(part) < 0) part = flipped(part);
    for (int k = 0; k < smooth && is_closed(part); ++k) part = loop_subdivide(part);
    shells.push_back(mesh_sdf(std::make_shared<const io::MeshQuery>(part)));
  }
  return solid(unite(shells), h);
}

}  // namespace imos::objects::detail
