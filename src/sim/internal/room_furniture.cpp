// Stage 2 of the room generator: furniture of the SSCNet-11 classes built from boxes and
// cylinders, placed by rejection sampling (docs/method.md §8), then small objects on the support
// surfaces the furniture offers. Regularities the learned prior should find: big pieces stand
// with their back to a wall and face the room, chairs surround tables and face them, nightstands
// flank beds, TVs stand on low furniture facing the sofa, objects lie on horizontal surfaces.
//
// Every piece is described in its own frame: x along its width, y from back (−) to front (+),
// z up from its base; a Frame maps that onto the floor plan.

#include <algorithm>
#include <deque>

#include "sim/internal/room_layout.h"
#include "sim/internal/room_materials.h"

namespace semfuse::sim::internal {

namespace {

enum Label { kChair = 4, kBed, kSofa, kTable, kTvs, kFurniture, kObjects };

constexpr float kPi = 3.14159265f;
constexpr float kDeg = kPi / 180.0f;

/// A horizontal surface that small objects may stand on.
struct Support {
  enum class Kind { kTable, kDesk, kShelf, kTop };
  Kind kind = Kind::kTop;
  OrientedRect rect;   ///< usable area (for round tops: the bounding square)
  bool round = false;  ///< usable area is the circle inscribed in rect
  float z_m = 0;
  float clearance_m = 0;  ///< free height above the surface
  int max_items = 3;
  std::vector<OrientedRect> taken;
};

class Furnisher {
 public:
  Furnisher(const SceneOptions& options, const RoomLayout& layout, SceneRng& rng, Scene* scene,
            std::vector<Solid>* out)
      : options_(options), layout_(layout), rng_(rng), scene_(scene), out_(out) {}

  void run();

 private:
  // --- Parts, in a piece's frame -------------------------------------------------------------
  /// Box centred at (x, y) in the frame, from height z0 to z0 + size.z.
  void box(const OrientedRect& f, int label, int mat, float x, float y, float z0,
           const Eigen::Vector3f& size, float local_yaw = 0) {
    Solid s;
    s.shape = Solid::Shape::kBox;
    const Eigen::Vector2f c = f.toWorld({x, y});
    s.centre = {c.x(), c.y(), z0 + 0.5f * size.z()};
    s.half_extent = 0.5f * size;
    s.yaw_rad = f.yaw + local_yaw;
    s.label = label;
    s.material = mat;
    out_->push_back(s);
  }
  void cylinder(const OrientedRect& f, int label, int mat, float x, float y, float z0, float r,
                float height) {
    Solid s;
    s.shape = Solid::Shape::kCylinder;
    const Eigen::Vector2f c = f.toWorld({x, y});
    s.centre = {c.x(), c.y(), z0 + 0.5f * height};
    s.half_extent = {r, r, 0.5f * height};
    s.yaw_rad = f.yaw;
    s.label = label;
    s.material = mat;
    out_->push_back(s);
  }
  int material(MaterialKind kind) { return addMaterial(scene_, kind, rng_); }

  // --- Placement ------------------------------------------------------------------------------
  float jitter() { return std::clamp(float(rng_.normal(0, 1.5)), -4.0f, 4.0f) * kDeg; }

  /// Inside the room, out of keep-out zones that apply to its height, clear of placed pieces.
  bool fits(const OrientedRect& r, float height, float margin) const {
    for (const Eigen::Vector2f& c : r.corners()) {
      if (c.x() < 0.01f || c.y() < 0.01f || c.x() > layout_.width_m - 0.01f ||
          c.y() > layout_.depth_m - 0.01f) {
        return false;
      }
    }
    for (const KeepOut& k : layout_.keep_out) {
      if (height > k.min_height_m && overlaps(r, k.rect, 0)) return false;
    }
    for (const OrientedRect& o : floor_items_) {
      if (overlaps(r, o, margin)) return false;
    }
    return true;
  }
  /// Reserves the footprint of a floor-standing piece.
  void reserve(const OrientedRect& r) { floor_items_.push_back(r); }

  /// A pose with the piece's back against a wall (edge `edge`, or a random edge weighted by
  /// length), a few degrees of yaw jitter, and the back corners 1–3 cm off the wall.
  bool againstWall(const Eigen::Vector2f& half, float height, OrientedRect* pose, int edge = -1,
                   int attempts = 25) {
    std::vector<double> weights;
    for (size_t i = 0; i < layout_.edges.size(); ++i) {
      const bool usable = layout_.edges[i].length > 2 * half.x() + 0.1f;
      weights.push_back(usable && (edge < 0 || int(i) == edge) ? layout_.edges[i].length : 0.0);
    }
    if (*std::max_element(weights.begin(), weights.end()) <= 0) return false;
    for (int a = 0; a < attempts; ++a) {
      const WallEdge& e = layout_.edges[rng_.weighted(weights)];
      OrientedRect r;
      r.half = half;
      r.yaw = e.facingYaw() + jitter();
      r.centre = e.at(rng_.uniformf(half.x() + 0.03, e.length - half.x() - 0.03), half.y());
      float closest = 1e9f;  // of the corners, to the wall
      for (const Eigen::Vector2f& c : r.corners())
        closest = std::min(closest, (c - e.start).dot(e.inward()));
      r.centre += (rng_.uniformf(0.01, 0.03) - closest) * e.inward();
      if (fits(r, height, 0.05f)) {
        *pose = r;
        return true;
      }
    }
    return false;
  }

  /// A free-standing pose, axis-aligned with the walls up to jitter, keeping `clearance` free
  /// around `half` (room for chairs and walking).
  bool freeStanding(const Eigen::Vector2f& half, float clearance, float height,
                    OrientedRect* pose) {
    for (int a = 0; a < 30; ++a) {
      OrientedRect r;
      r.yaw = rng_.integer(0, 3) * 0.5f * kPi + jitter();
      r.half = half;
      r.centre = {rng_.uniformf(0, layout_.width_m), rng_.uniformf(0, layout_.depth_m)};
      OrientedRect zone = r;
      zone.half += Eigen::Vector2f::Constant(clearance);
      if (fits(zone, height, 0.05f)) {
        *pose = r;
        return true;
      }
    }
    return false;
  }

  /// A pose given relative to `parent`'s frame; accepted if it fits.
  bool relativeTo(const OrientedRect& parent, const Eigen::Vector2f& local, float local_yaw,
                  const Eigen::Vector2f& half, float height, float margin, OrientedRect* pose) {
    OrientedRect r;
    r.centre = parent.toWorld(local);
    r.yaw = parent.yaw + local_yaw;
    r.half = half;
    if (!fits(r, height, margin)) return false;
    *pose = r;
    return true;
  }

  /// Registers a support surface; null when it is too small or too low to hold anything.
  Support* addSupport(Support::Kind kind, const OrientedRect& frame, const Eigen::Vector2f& local,
                      const Eigen::Vector2f& half, float z, float clearance, int max_items,
                      bool round = false) {
    if (half.minCoeff() < 0.05f || clearance < 0.06f) return nullptr;
    Support s;
    s.kind = kind;
    s.rect.centre = frame.toWorld(local);
    s.rect.yaw = frame.yaw;
    s.rect.half = half;
    s.round = round;
    s.z_m = z;
    s.clearance_m = clearance;
    s.max_items = max_items;
    supports_.push_back(s);
    return &supports_.back();
  }
  /// Clearance above a surface at height z that has nothing above it but the ceiling.
  float openClearance(float z) const { return std::min(0.45f, layout_.height_m - z - 0.05f); }

  // --- Pieces (each returns the number of pieces placed) ---------------------------------------
  int bedGroup();
  int sofaGroup();
  int tvGroup();
  int diningGroup();
  int deskGroup();
  int wardrobe();
  int cabinet();
  int shelf();
  int armchair();
  int plant();
  int floorLamp();

  void buildBed(const OrientedRect& f, float length, float head_t, float head_h);
  void buildChair(const OrientedRect& f);
  void buildSofa(const OrientedRect& f, int label, float seat_h, float back_h, float arm_w,
                 float arm_h, float back_t);
  Support* buildTableTop(const OrientedRect& f, int label, float height, bool round,
                         Support::Kind kind);
  Support* buildCabinet(const OrientedRect& f, float height, int label);
  int buildTv(const OrientedRect& stand, float top_z, float max_width, Support* on);
  int chairAt(const OrientedRect& table, const Eigen::Vector2f& local, float local_yaw);

  // --- Small objects ----------------------------------------------------------------------------
  void populateSupports();
  bool placeObject(Support* s);

  const SceneOptions& options_;
  const RoomLayout& layout_;
  SceneRng& rng_;
  Scene* scene_;
  std::vector<Solid>* out_;
  std::vector<OrientedRect> floor_items_;
  std::deque<Support> supports_;  // deque: Support pointers stay valid as it grows
  OrientedRect sofa_pose_;
  bool has_sofa_ = false;
  float chair_seat_w_ = 0.45f, chair_seat_d_ = 0.45f;  // of the chair being built
  int wood_mat_ = 0, metal_mat_ = 0;                   // shared by a room's furniture
};

// ----------------------------------------------------------------------------------------------
// Parts of pieces.

void Furnisher::buildBed(const OrientedRect& f, float length, float head_t, float head_h) {
  const float w = 2 * f.half.x(), hy = f.half.y();
  const int frame_mat = rng_.chance(0.6) ? wood_mat_ : material(MaterialKind::kFabric);
  const int mattress_mat = material(MaterialKind::kFabric);
  const float base_h = rng_.uniformf(0.2, 0.32), mattress_h = rng_.uniformf(0.15, 0.25);
  // Headboard against the wall, base in front of it, mattress, blanket and pillows on top.
  box(f, kBed, frame_mat, 0, -hy + head_t / 2, 0, {w, head_t, head_h});
  const float base_y = -hy + head_t + length / 2;
  box(f, kBed, frame_mat, 0, base_y, 0, {w, length, base_h});
  box(f, kBed, mattress_mat, 0, base_y, base_h, {w - 0.04f, length - 0.04f, mattress_h});
  const float top = base_h + mattress_h;
  const float blanket_l = length * rng_.uniformf(0.55, 0.7);
  box(f, kBed, material(MaterialKind::kFabric), 0, hy - 0.02f - blanket_l / 2, top,
      {w - 0.06f, blanket_l, rng_.uniformf(0.02, 0.05)});
  const int pillows = w > 1.2f ? 2 : 1;
  const int pillow_mat = material(MaterialKind::kFabric);
  const float pw = std::min(0.65f, (w - 0.12f) / pillows - 0.04f);
  for (int i = 0; i < pillows; ++i) {
    const float x = pillows == 1 ? 0.0f : (i == 0 ? -1.0f : 1.0f) * (pw / 2 + 0.03f);
    box(f, kBed, pillow_mat, x, -hy + head_t + 0.25f, top,
        {pw, rng_.uniformf(0.3, 0.4), rng_.uniformf(0.08, 0.15)}, rng_.uniformf(-3, 3) * kDeg);
  }
}

void Furnisher::buildChair(const OrientedRect& f) {
  const float w = 2 * f.half.x(), d = 2 * f.half.y();
  const float seat_h = rng_.uniformf(0.42, 0.48), seat_t = rng_.uniformf(0.03, 0.06);
  const int seat_mat = rng_.chance(0.5) ? wood_mat_ : material(MaterialKind::kFabric);
  const int leg_mat = rng_.chance(0.5) ? wood_mat_ : metal_mat_;
  const bool round_legs = rng_.chance(0.5);
  const float leg = rng_.uniformf(0.025, 0.04), inset = rng_.uniformf(0.01, 0.03);
  for (int sx : {-1, 1}) {
    for (int sy : {-1, 1}) {
      const float x = sx * (w / 2 - inset - leg / 2), y = sy * (d / 2 - inset - leg / 2);
      if (round_legs) {
        cylinder(f, kChair, leg_mat, x, y, 0, leg / 2, seat_h - seat_t);
      } else {
        box(f, kChair, leg_mat, x, y, 0, {leg, leg, seat_h - seat_t});
      }
    }
  }
  box(f, kChair, seat_mat, 0, 0, seat_h - seat_t, {w, d, seat_t});
  const float back_t = rng_.uniformf(0.025, 0.05);
  box(f, kChair, seat_mat, 0, -d / 2 + back_t / 2, seat_h,
      {w - rng_.uniformf(0, 0.06), back_t, rng_.uniformf(0.35, 0.5)});
}

void Furnisher::buildSofa(const OrientedRect& f, int label, float seat_h, float back_h, float arm_w,
                          float arm_h, float back_t) {
  const float w = 2 * f.half.x(), d = 2 * f.half.y();
  const int cover =
      rng_.chance(0.25) ? material(MaterialKind::kLeather) : material(MaterialKind::kFabric);
  const int cushion_mat = rng_.chance(0.6) ? cover : material(MaterialKind::kFabric);
  float z = 0;
  if (rng_.chance(0.6)) {  // short feet
    z = rng_.uniformf(0.04, 0.1);
    const float r = rng_.uniformf(0.015, 0.03);
    for (int sx : {-1, 1}) {
      for (int sy : {-1, 1}) {
        cylinder(f, label, metal_mat_, sx * (w / 2 - 0.06f), sy * (d / 2 - 0.06f), 0, r, z);
      }
    }
  }
  const float cushion_h = rng_.uniformf(0.1, 0.15);
  const float base_top = std::max(z + 0.08f, seat_h - cushion_h);
  box(f, label, cover, 0, 0, z, {w, d, base_top - z});
  box(f, label, cover, 0, -d / 2 + back_t / 2, base_top,
      {w - 2 * arm_w, back_t, back_h - base_top});
  for (int sx : {-1, 1}) {
    box(f, label, cover, sx * (w / 2 - arm_w / 2), 0, base_top, {arm_w, d, arm_h - base_top});
  }
  const float inner = w - 2 * arm_w;
  const int cushions = std::max(1, std::min(3, int(inner / 0.6f)));
  const float cw = inner / cushions;
  const float cd = d - back_t - 0.01f;
  for (int i = 0; i < cushions; ++i) {
    box(f, label, cushion_mat, -inner / 2 + cw * (i + 0.5f), d / 2 - cd / 2, base_top,
        {cw - 0.008f, cd, cushion_h});
  }
}

Support* Furnisher::buildTableTop(const OrientedRect& f, int label, float height, bool round,
                                  Support::Kind kind) {
  const float top_t = rng_.uniformf(0.025, 0.05);
  const int top_mat = rng_.chance(0.7) ? wood_mat_ : material(MaterialKind::kLacquer);
  const int leg_mat = rng_.chance(0.5) ? top_mat : metal_mat_;
  const float hx = f.half.x(), hy = f.half.y();
  const float leg_h = height - top_t;
  if (round) {
    const float r = hx;
    if (rng_.chance(0.5)) {  // pedestal: foot disk and column
      const float foot_t = rng_.uniformf(0.02, 0.04);
      cylinder(f, label, leg_mat, 0, 0, 0, rng_.uniformf(0.45, 0.55) * r, foot_t);
      cylinder(f, label, leg_mat, 0, 0, foot_t, rng_.uniformf(0.035, 0.06), leg_h - foot_t);
    } else {
      const float lr = rng_.uniformf(0.015, 0.03), at = 0.62f * r;
      for (int i = 0; i < 4; ++i) {
        const float a = kPi / 4 + i * kPi / 2;
        cylinder(f, label, leg_mat, at * std::cos(a), at * std::sin(a), 0, lr, leg_h);
      }
    }
    cylinder(f, label, top_mat, 0, 0, leg_h, r, top_t);
  } else {
    const bool round_legs = rng_.chance(0.4);
    const float leg = rng_.uniformf(0.04, 0.07), inset = rng_.uniformf(0.02, 0.08);
    for (int sx : {-1, 1}) {
      for (int sy : {-1, 1}) {
        const float x = sx * (hx - inset - leg / 2), y = sy * (hy - inset - leg / 2);
        if (round_legs) {
          cylinder(f, label, leg_mat, x, y, 0, leg / 2, leg_h);
        } else {
          box(f, label, leg_mat, x, y, 0, {leg, leg, leg_h});
        }
      }
    }
    box(f, label, top_mat, 0, 0, leg_h, {2 * hx, 2 * hy, top_t});
  }
  const float margin = 0.03f;
  return addSupport(kind, f, {0, 0}, {hx - margin, hy - margin}, height, openClearance(height),
                    int(std::clamp(4 * hx * hy / 0.15f, 1.0f, 5.0f)), round);
}

Support* Furnisher::buildCabinet(const OrientedRect& f, float height, int label) {
  const float w = 2 * f.half.x(), d = 2 * f.half.y();
  const int mat = rng_.chance(0.5) ? wood_mat_ : material(MaterialKind::kLacquer);
  float z = 0;
  if (rng_.chance(0.5)) {  // recessed plinth
    z = rng_.uniformf(0.05, 0.1);
    box(f, label, mat, 0, -0.02f, 0, {w - 0.06f, d - 0.06f, z});
  } else if (rng_.chance(0.5)) {  // legs
    z = rng_.uniformf(0.08, 0.15);
    const float r = rng_.uniformf(0.012, 0.025);
    for (int sx : {-1, 1}) {
      for (int sy : {-1, 1}) {
        cylinder(f, label, metal_mat_, sx * (w / 2 - 0.04f), sy * (d / 2 - 0.04f), 0, r, z);
      }
    }
  }
  box(f, label, mat, 0, 0, z, {w, d, height - z});
  return addSupport(Support::Kind::kTop, f, {0, 0}, {w / 2 - 0.03f, d / 2 - 0.03f}, height,
                    openClearance(height), height < 1.3f ? 3 : 2);
}

int Furnisher::buildTv(const OrientedRect& stand, float top_z, float max_width, Support* on) {
  const float w = std::min(max_width, rng_.uniformf(0.8, 1.5));
  const float screen_h = w * rng_.uniformf(0.56, 0.6);
  const float depth = rng_.chance(0.8) ? rng_.uniformf(0.03, 0.06) : rng_.uniformf(0.08, 0.12);
  const float foot_w = std::min(w * 0.4f, rng_.uniformf(0.2, 0.4)),
              foot_d = rng_.uniformf(0.15, 0.22);
  const float foot_t = rng_.uniformf(0.015, 0.03), neck = rng_.uniformf(0.04, 0.1);
  if (top_z + foot_t + neck + screen_h > layout_.height_m - 0.1f) return 0;
  const float y = -stand.half.y() + foot_d / 2 + 0.03f;
  const int body = material(MaterialKind::kPlastic);
  box(stand, kTvs, body, 0, y, top_z, {foot_w, foot_d, foot_t});
  box(stand, kTvs, body, 0, y, top_z + foot_t, {0.06f, 0.03f, neck});
  box(stand, kTvs, material(MaterialKind::kScreen), 0, y, top_z + foot_t + neck,
      {w, depth, screen_h});
  if (on) {  // objects on the stand must keep clear of the foot and the screen above it
    OrientedRect r;
    r.centre = stand.toWorld({0, y});
    r.yaw = stand.yaw;
    r.half = {w / 2, std::max(foot_d, depth) / 2};
    on->taken.push_back(r);
  }
  return 1;
}

int Furnisher::chairAt(const OrientedRect& table, const Eigen::Vector2f& local, float local_yaw) {
  const Eigen::Vector2f half(chair_seat_w_ / 2, chair_seat_d_ / 2);
  OrientedRect pose;
  if (!relativeTo(table, local, local_yaw + jitter(), half, 1.0f, 0.03f, &pose)) return 0;
  reserve(pose);
  buildChair(pose);
  return 1;
}

// ----------------------------------------------------------------------------------------------
// Groups.

int Furnisher::bedGroup() {
  const bool dbl = rng_.chance(0.6);
  const float w = dbl ? rng_.uniformf(1.4, 1.8) : rng_.uniformf(0.9, 1.0);
  const float length = rng_.uniformf(1.95, 2.1), head_t = rng_.uniformf(0.05, 0.08);
  const float head_h = rng_.uniformf(0.8, 1.2);
  OrientedRect pose;
  if (!againstWall({w / 2, (length + head_t) / 2}, head_h, &pose)) return 0;
  reserve(pose);
  buildBed(pose, length, head_t, head_h);
  int placed = 1;
  // Nightstands flank the bed at its head.
  const float nw = rng_.uniformf(0.38, 0.5), nd = rng_.uniformf(0.35, 0.45);
  const float nh = rng_.uniformf(0.45, 0.6);
  for (int side : {-1, 1}) {
    if (!rng_.chance(dbl ? 0.85 : 0.6)) continue;
    OrientedRect ns;
    const Eigen::Vector2f local(side * (w / 2 + 0.05f + nw / 2), -pose.half.y() + nd / 2);
    if (!relativeTo(pose, local, jitter(), {nw / 2, nd / 2}, nh, 0.02f, &ns)) continue;
    reserve(ns);
    buildCabinet(ns, nh, kFurniture);
    ++placed;
  }
  return placed;
}

int Furnisher::sofaGroup() {
  const float w = rng_.uniformf(1.4, 2.4), d = rng_.uniformf(0.8, 0.95);
  const float back_h = rng_.uniformf(0.75, 0.9);
  OrientedRect pose;
  if (!againstWall({w / 2, d / 2}, back_h, &pose)) return 0;
  reserve(pose);
  buildSofa(pose, kSofa, rng_.uniformf(0.4, 0.46), back_h, rng_.uniformf(0.1, 0.2),
            rng_.uniformf(0.55, 0.65), rng_.uniformf(0.15, 0.25));
  sofa_pose_ = pose;
  has_sofa_ = true;
  int placed = 1;
  // Coffee table in front.
  if (rng_.chance(0.8)) {
    const float cw = std::min(w - 0.2f, rng_.uniformf(0.8, 1.2)), cd = rng_.uniformf(0.45, 0.7);
    const float ch = rng_.uniformf(0.38, 0.48);
    const bool round = rng_.chance(0.25);
    const Eigen::Vector2f half =
        round ? Eigen::Vector2f::Constant(cd / 2) : Eigen::Vector2f(cw / 2, cd / 2);
    OrientedRect table;
    const Eigen::Vector2f local(rng_.uniformf(-0.1, 0.1),
                                d / 2 + rng_.uniformf(0.35, 0.5) + half.y());
    if (relativeTo(pose, local, jitter(), half, ch, 0.05f, &table)) {
      reserve(table);
      buildTableTop(table, kTable, ch, round, Support::Kind::kTable);
      ++placed;
      // An armchair beside it, facing it.
      if (rng_.chance(0.4)) {
        const float aw = rng_.uniformf(0.7, 0.9), ad = rng_.uniformf(0.7, 0.85);
        const int side = rng_.chance(0.5) ? 1 : -1;
        OrientedRect chair;
        const Eigen::Vector2f at(side * (half.x() + rng_.uniformf(0.3, 0.5) + ad / 2), 0);
        if (relativeTo(table, at, side * 0.5f * kPi + jitter(), {aw / 2, ad / 2}, 0.9f, 0.05f,
                       &chair)) {
          reserve(chair);
          buildSofa(chair, kChair, rng_.uniformf(0.4, 0.46), rng_.uniformf(0.75, 0.9),
                    rng_.uniformf(0.1, 0.16), rng_.uniformf(0.55, 0.65), rng_.uniformf(0.12, 0.2));
          ++placed;
        }
      }
    }
  }
  return placed;
}

int Furnisher::tvGroup() {
  const float w = rng_.uniformf(1.0, 1.8), d = rng_.uniformf(0.35, 0.5);
  const float h = rng_.uniformf(0.4, 0.6);
  // Prefer the wall facing the sofa.
  int facing = -1;
  if (has_sofa_) {
    const Eigen::Vector2f front = sofa_pose_.axisY();
    for (size_t i = 0; i < layout_.edges.size(); ++i) {
      if (layout_.edges[i].inward().dot(front) < -0.9f) facing = int(i);
    }
  }
  OrientedRect pose;
  if (!againstWall({w / 2, d / 2}, 1.6f, &pose, facing, 15) &&
      !againstWall({w / 2, d / 2}, 1.6f, &pose)) {
    return 0;
  }
  reserve(pose);
  Support* top = buildCabinet(pose, h, kFurniture);
  return 1 + buildTv(pose, h, w, top);
}

int Furnisher::diningGroup() {
  chair_seat_w_ = rng_.uniformf(0.4, 0.5);
  chair_seat_d_ = rng_.uniformf(0.4, 0.5);
  const float gap = rng_.uniformf(0.06, 0.15);
  const float h = rng_.uniformf(0.72, 0.77);
  const bool round = rng_.chance(0.3);
  OrientedRect table;
  const float ring = gap + chair_seat_d_ + 0.05f;  // chairs around the table
  if (round) {
    const float r = rng_.uniformf(0.4, 0.6);
    if (!freeStanding({r, r}, ring, h, &table)) return 0;
    reserve(table);
    buildTableTop(table, kTable, h, true, Support::Kind::kTable);
    int placed = 1;
    const int n = rng_.integer(2, r > 0.5f ? 5 : 4);
    const float phase = rng_.uniformf(0, 2 * kPi);
    for (int i = 0; i < n; ++i) {
      const float a = phase + 2 * kPi * i / n, dist = r + gap + chair_seat_d_ / 2;
      placed += chairAt(table, {dist * std::cos(a), dist * std::sin(a)}, a + 0.5f * kPi);
    }
    return placed;
  }
  const float w = rng_.uniformf(0.8, 1.8), d = std::min(w, rng_.uniformf(0.7, 1.0));
  if (!freeStanding({w / 2, d / 2}, ring, h, &table)) return 0;
  reserve(table);
  buildTableTop(table, kTable, h, false, Support::Kind::kTable);
  int placed = 1;
  const int per_side = std::max(1, int(w / 0.6f));
  for (int side : {-1, 1}) {
    for (int i = 0; i < per_side; ++i) {
      if (!rng_.chance(0.85)) continue;
      const float x = -w / 2 + w * (i + 0.5f) / per_side;
      const float y = side * (d / 2 + gap + chair_seat_d_ / 2);
      placed += chairAt(table, {x, y}, side > 0 ? kPi : 0.0f);
    }
  }
  for (int end : {-1, 1}) {
    if (!rng_.chance(0.3)) continue;
    placed += chairAt(table, {end * (w / 2 + gap + chair_seat_d_ / 2), 0}, end * 0.5f * kPi);
  }
  return placed;
}

int Furnisher::deskGroup() {
  const float w = rng_.uniformf(1.0, 1.6), d = rng_.uniformf(0.55, 0.75);
  const float h = rng_.uniformf(0.72, 0.76);
  OrientedRect desk;
  if (!againstWall({w / 2, d / 2}, h, &desk)) return 0;
  reserve(desk);
  Support* top = buildTableTop(desk, kTable, h, false, Support::Kind::kDesk);
  int placed = 1;
  // A monitor (tvs) at the back of the desk, sometimes.
  if (rng_.chance(0.5)) {
    OrientedRect frame = desk;
    frame.half.y() -= 0.03f;
    buildTv(frame, h, std::min(0.7f, w - 0.2f), top);
    if (top) top->max_items = std::max(1, top->max_items - 1);
  }
  chair_seat_w_ = rng_.uniformf(0.42, 0.5);
  chair_seat_d_ = rng_.uniformf(0.42, 0.5);
  placed += chairAt(
      desk, {rng_.uniformf(-0.15, 0.15), d / 2 + rng_.uniformf(0.08, 0.3) + chair_seat_d_ / 2},
      kPi);
  return placed;
}

int Furnisher::wardrobe() {
  const float w = rng_.uniformf(0.8, 2.0), d = rng_.uniformf(0.55, 0.65);
  const float h = std::min(rng_.uniformf(1.8, 2.3), layout_.height_m - 0.15f);
  OrientedRect pose;
  if (!againstWall({w / 2, d / 2}, h, &pose)) return 0;
  reserve(pose);
  buildCabinet(pose, h, kFurniture);
  return 1;
}

int Furnisher::cabinet() {
  const float w = rng_.uniformf(0.6, 1.6), d = rng_.uniformf(0.4, 0.55);
  const float h = rng_.uniformf(0.7, 1.1);
  OrientedRect pose;
  if (!againstWall({w / 2, d / 2}, h, &pose)) return 0;
  reserve(pose);
  buildCabinet(pose, h, kFurniture);
  return 1;
}

int Furnisher::shelf() {
  const float w = rng_.uniformf(0.6, 1.2), d = rng_.uniformf(0.28, 0.4);
  const float h = std::min(rng_.uniformf(1.0, 2.1), layout_.height_m - 0.2f);
  OrientedRect f;
  if (!againstWall({w / 2, d / 2}, h, &f)) return 0;
  reserve(f);
  const int mat = rng_.chance(0.6) ? wood_mat_ : material(MaterialKind::kLacquer);
  const float panel = rng_.uniformf(0.018, 0.03), back_t = 0.01f;
  const float kick = rng_.uniformf(0.04, 0.1);
  const int boards = std::max(3, int(std::lround(h / 0.38f)) + 1);
  // Boards span the full width; the side panels are stacked segments between them, so that
  // every part rests on the one below.
  box(f, kFurniture, mat, 0, -d / 2 + back_t / 2, 0, {w, back_t, h});
  const float body_d = d - back_t, body_y = back_t / 2;
  const float pitch = (h - kick - panel) / float(boards - 1);
  float below = 0;  // top of the part below the next side segments
  for (int b = 0; b < boards; ++b) {
    const float z = kick + b * pitch;
    for (int sx : {-1, 1}) {
      box(f, kFurniture, mat, sx * (w / 2 - panel / 2), body_y, below, {panel, body_d, z - below});
    }
    box(f, kFurniture, mat, 0, body_y, z, {w, body_d, panel});
    below = z + panel;
    const float clearance = b + 1 < boards ? pitch - panel : openClearance(below);
    addSupport(Support::Kind::kShelf, f, {0, body_y}, {w / 2 - panel - 0.01f, body_d / 2 - 0.01f},
               below, clearance, 4);
  }
  return 1;
}

int Furnisher::armchair() {
  const float w = rng_.uniformf(0.7, 0.9), d = rng_.uniformf(0.7, 0.85);
  const float back_h = rng_.uniformf(0.75, 0.95);
  OrientedRect pose;
  if (!againstWall({w / 2, d / 2}, back_h, &pose)) return 0;
  reserve(pose);
  buildSofa(pose, kChair, rng_.uniformf(0.4, 0.46), back_h, rng_.uniformf(0.1, 0.16),
            rng_.uniformf(0.55, 0.65), rng_.uniformf(0.12, 0.2));
  return 1;
}

int Furnisher::plant() {
  const float pot_r = rng_.uniformf(0.1, 0.2), pot_h = rng_.uniformf(0.25, 0.45);
  const float leaves_r = pot_r * rng_.uniformf(1.3, 1.8), leaves_h = rng_.uniformf(0.4, 0.9);
  OrientedRect pose;
  if (!againstWall({leaves_r, leaves_r}, pot_h + leaves_h, &pose)) return 0;
  reserve(pose);
  cylinder(pose, kObjects, material(MaterialKind::kCeramic), 0, 0, 0, pot_r, pot_h);
  cylinder(pose, kObjects, material(MaterialKind::kPlant), 0, 0, pot_h, leaves_r, leaves_h);
  return 1;
}

int Furnisher::floorLamp() {
  const float shade_r = rng_.uniformf(0.15, 0.25), pole_h = rng_.uniformf(1.2, 1.5);
  const float shade_h = rng_.uniformf(0.2, 0.3);
  OrientedRect pose;
  if (!againstWall({shade_r, shade_r}, pole_h + shade_h, &pose)) return 0;
  reserve(pose);
  const float base_t = 0.03f;
  cylinder(pose, kObjects, metal_mat_, 0, 0, 0, rng_.uniformf(0.12, 0.16), base_t);
  cylinder(pose, kObjects, metal_mat_, 0, 0, base_t, 0.012f, pole_h - base_t);
  cylinder(pose, kObjects, material(MaterialKind::kFabric), 0, 0, pole_h, shade_r, shade_h);
  return 1;
}

// ----------------------------------------------------------------------------------------------
// Small objects on supports.

bool Furnisher::placeObject(Support* s) {
  enum Type { kBook, kBookRow, kCup, kVase, kBottle, kBox, kBowl, kLaptop, kLamp };
  // What stands where: book, book row, cup, vase, bottle, box, bowl, laptop, lamp.
  static const std::vector<double> kShelfMix = {1, 4, 0.5, 1.5, 0.5, 2, 0.5, 0, 0};
  static const std::vector<double> kTableMix = {2, 0, 3, 1.5, 1.5, 1, 2, 0.5, 0};
  static const std::vector<double> kDeskMix = {2, 0.5, 2, 0.5, 1, 1, 0, 2, 1.5};
  static const std::vector<double> kTopMix = {1.5, 0.5, 1, 2, 1, 2, 1, 0, 1.5};
  const std::vector<double>& weights = s->kind == Support::Kind::kShelf   ? kShelfMix
                                       : s->kind == Support::Kind::kTable ? kTableMix
                                       : s->kind == Support::Kind::kDesk  ? kDeskMix
                                                                          : kTopMix;
  const Type type = Type(rng_.weighted(weights));
  // Dimensions: footprint half sizes and height.
  Eigen::Vector2f half;
  float height = 0;
  int row = 1;
  float book_t = 0.03f;
  switch (type) {
    case kBook:
      half = {rng_.uniformf(0.075, 0.12), rng_.uniformf(0.1, 0.15)};
      height = rng_.uniformf(0.02, 0.05);
      row = rng_.chance(0.35) ? rng_.integer(2, 4) : 1;  // a stack
      break;
    case kBookRow:
      row = rng_.integer(3, 12);
      book_t = rng_.uniformf(0.015, 0.045);
      half = {0.5f * row * (book_t + 0.003f), rng_.uniformf(0.06, 0.11)};
      height = std::min(s->clearance_m - 0.02f, rng_.uniformf(0.18, 0.32));
      break;
    case kCup:
      half.setConstant(rng_.uniformf(0.035, 0.045));
      height = rng_.uniformf(0.08, 0.11);
      break;
    case kVase:
      half.setConstant(rng_.uniformf(0.05, 0.1));
      height = rng_.uniformf(0.15, 0.35);
      break;
    case kBottle:
      half.setConstant(rng_.uniformf(0.03, 0.04));
      height = rng_.uniformf(0.2, 0.3);
      break;
    case kBox:
      half = {rng_.uniformf(0.04, 0.15), rng_.uniformf(0.04, 0.15)};
      height = rng_.uniformf(0.05, 0.25);
      break;
    case kBowl:
      half.setConstant(rng_.uniformf(0.08, 0.14));
      height = rng_.uniformf(0.05, 0.08);
      break;
    case kLaptop:
      half = {rng_.uniformf(0.15, 0.18), rng_.uniformf(0.11, 0.125)};
      height = 0.02f;
      break;
    case kLamp:
      half.setConstant(rng_.uniformf(0.1, 0.15));
      height = rng_.uniformf(0.35, 0.55);
      break;
  }
  const float total_h = type == kBook ? height * row : height;
  if (total_h > s->clearance_m - 0.02f || height < 0.01f) return false;
  const bool axis_free = type == kCup || type == kVase || type == kBottle || type == kBowl ||
                         type == kLamp;  // cylinders
  for (int attempt = 0; attempt < 12; ++attempt) {
    OrientedRect r;
    r.half = half;
    r.yaw = s->rect.yaw + (axis_free ? 0.0f : rng_.uniformf(-12, 12) * kDeg);
    const Eigen::Vector2f room = s->rect.half - half;
    if (room.minCoeff() <= 0) return false;
    r.centre =
        s->rect.toWorld({rng_.uniformf(-room.x(), room.x()), rng_.uniformf(-room.y(), room.y())});
    bool inside = true;
    for (const Eigen::Vector2f& c : r.corners()) {
      const Eigen::Vector2f l = s->rect.toLocal(c);
      inside = inside && (s->round ? l.norm() <= s->rect.half.x()
                                   : (l.cwiseAbs() - s->rect.half).maxCoeff() <= 0);
    }
    bool clear = inside;
    for (const OrientedRect& o : s->taken) clear = clear && !overlaps(r, o, 0.02f);
    if (!clear) continue;
    s->taken.push_back(r);
    const float z = s->z_m;
    switch (type) {
      case kBook: {
        const int mat = material(MaterialKind::kPaper);
        OrientedRect b = r;
        for (int i = 0; i < row; ++i) {  // each book of a stack rests on the one below
          box(b, kObjects, rng_.chance(0.5) ? mat : material(MaterialKind::kPaper), 0, 0,
              z + i * height, {2 * b.half.x(), 2 * b.half.y(), height},
              i == 0 ? 0.0f : rng_.uniformf(-6, 6) * kDeg);
          b.half *= 0.97f;
        }
        break;
      }
      case kBookRow: {
        float x = -half.x();
        for (int i = 0; i < row; ++i) {
          const float bh = height * rng_.uniformf(0.75, 1.0);
          box(r, kObjects, material(MaterialKind::kPaper), x + book_t / 2, 0, z,
              {book_t, 2 * half.y() * rng_.uniformf(0.8, 1.0), bh});
          x += book_t + 0.003f;
        }
        break;
      }
      case kCup:
        cylinder(r, kObjects, material(MaterialKind::kCeramic), 0, 0, z, half.x(), height);
        break;
      case kVase:
        cylinder(r, kObjects, material(MaterialKind::kCeramic), 0, 0, z, half.x(), height);
        break;
      case kBottle: {
        const int mat = material(rng_.chance(0.5) ? MaterialKind::kGlass : MaterialKind::kPlastic);
        const float neck = height * 0.3f;
        cylinder(r, kObjects, mat, 0, 0, z, half.x(), height - neck);
        cylinder(r, kObjects, mat, 0, 0, z + height - neck, 0.35f * half.x(), neck);
        break;
      }
      case kBox:
        box(r, kObjects, material(rng_.chance(0.5) ? MaterialKind::kPaper : MaterialKind::kPlastic),
            0, 0, z, {2 * half.x(), 2 * half.y(), height});
        break;
      case kBowl:
        cylinder(r, kObjects, material(MaterialKind::kCeramic), 0, 0, z, half.x(), height);
        break;
      case kLaptop:
        box(r, kObjects, metal_mat_, 0, 0, z, {2 * half.x(), 2 * half.y(), height});
        break;
      case kLamp: {
        const float base_t = 0.02f, shade_h = 0.4f * height;
        const int metal = metal_mat_;
        cylinder(r, kObjects, metal, 0, 0, z, 0.6f * half.x(), base_t);
        cylinder(r, kObjects, metal, 0, 0, z + base_t, 0.01f, height - shade_h - base_t);
        cylinder(r, kObjects, material(MaterialKind::kFabric), 0, 0, z + height - shade_h, half.x(),
                 shade_h);
        break;
      }
    }
    return true;
  }
  return false;
}

void Furnisher::populateSupports() {
  for (Support& s : supports_) {
    const int n = rng_.integer(0, s.max_items);
    for (int i = 0; i < n; ++i) placeObject(&s);
  }
}

// ----------------------------------------------------------------------------------------------

void Furnisher::run() {
  wood_mat_ = material(MaterialKind::kWood);
  metal_mat_ = material(MaterialKind::kMetal);
  using Group = int (Furnisher::*)();
  struct Programme {  // a room type: the furniture one would expect, mandatory groups first
    std::vector<Group> mandatory;
    std::vector<Group> optional;
    std::vector<double> weights;  ///< of the optional groups
  };
  static const Programme kProgrammes[4] = {
      {// bedroom
       {&Furnisher::bedGroup},
       {&Furnisher::wardrobe, &Furnisher::cabinet, &Furnisher::shelf, &Furnisher::deskGroup,
        &Furnisher::tvGroup, &Furnisher::armchair, &Furnisher::plant, &Furnisher::floorLamp,
        &Furnisher::sofaGroup},
       {3, 2, 2, 2, 1.5, 1, 1, 0.5, 0.7}},
      {// living room
       {&Furnisher::sofaGroup, &Furnisher::tvGroup},
       {&Furnisher::shelf, &Furnisher::cabinet, &Furnisher::armchair, &Furnisher::diningGroup,
        &Furnisher::plant, &Furnisher::floorLamp, &Furnisher::sofaGroup},
       {3, 2, 1.5, 1, 2, 1, 0.7}},
      {// dining room
       {&Furnisher::diningGroup},
       {&Furnisher::cabinet, &Furnisher::shelf, &Furnisher::plant, &Furnisher::tvGroup,
        &Furnisher::sofaGroup, &Furnisher::armchair},
       {3, 2, 2, 1, 1.5, 1}},
      {// study
       {&Furnisher::deskGroup, &Furnisher::shelf},
       {&Furnisher::deskGroup, &Furnisher::cabinet, &Furnisher::shelf, &Furnisher::sofaGroup,
        &Furnisher::armchair, &Furnisher::plant, &Furnisher::diningGroup, &Furnisher::tvGroup},
       {2, 2, 2, 1.5, 1, 1, 1, 0.5}},
  };
  // Bedrooms and living rooms are the commonest rooms of a home.
  static const std::vector<double> kProgrammeWeights = {0.3, 0.3, 0.2, 0.2};
  const Programme& programme = kProgrammes[rng_.weighted(kProgrammeWeights)];
  const int target = rng_.integer(options_.min_furniture,
                                  std::max(options_.min_furniture, options_.max_furniture));
  int placed = 0;
  for (Group g : programme.mandatory) placed += (this->*g)();
  for (int failures = 0; placed < target && failures < 25;) {
    const int n = (this->*programme.optional[rng_.weighted(programme.weights)])();
    placed += n;
    failures += n == 0;
  }
  populateSupports();
}

}  // namespace

void furnishRoom(const SceneOptions& options, const RoomLayout& layout, SceneRng& rng, Scene* scene,
                 std::vector<Solid>* furniture) {
  Furnisher(options, layout, rng, scene, furniture).run();
}

}  // namespace semfuse::sim::internal
