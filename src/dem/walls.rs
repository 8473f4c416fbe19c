//! Walls: bottom plane, top plane (servo-controlled or fixed, with an optional central hole),
//! side walls (cylinder or box) and the octagonal penetrometer with its pointed tip.
//! Each wall gives, for a sphere, the overlap and the unit normal from the sphere to the wall.
use super::Vec3;
use crate::vec3::{dot, norm, scale, sub};
use std::f64::consts::PI;

/// Wall slots in the per-particle wall history.
pub const BOTTOM: usize = 0;
pub const TOP: usize = 1;
pub const SIDE0: usize = 2;
pub const PENETROMETER: usize = 6;
pub const N_SLOTS: usize = 7;

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub enum Side {
    None,
    Cylinder { radius: f64 },
    Box { min: [f64; 2], max: [f64; 2] },
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct TopWall {
    pub z: f64,
    /// Vertical speed [m/s] (negative = down).
    pub v: f64,
    /// Radius of the central hole the penetrometer passes through (0 = none).
    pub hole_radius: f64,
}

/// The stress servo of the top wall (thesis Ch. 4), every step: down at `max_wall_speed`
/// while the stress is below `approach_fraction` of the target, then
/// `v = -clamp(gain * (target - stress) / target, -vmax, vmax)` (gain in m/s).
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct Servo {
    /// Target vertical stress [Pa].
    pub target_stress: f64,
    /// Approach speed and speed limit [m/s].
    pub max_wall_speed: f64,
    /// Proportional gain [m/s].
    pub gain: f64,
    pub approach_fraction: f64,
}

impl Servo {
    /// Wall speed [m/s] (negative = down) for the measured stress.
    pub fn speed(&self, stress: f64) -> f64 {
        let (st, vmax) = (self.target_stress, self.max_wall_speed);
        if stress < self.approach_fraction * st {
            -vmax
        } else {
            let err = (st - stress) / st;
            -(self.gain * err).clamp(-vmax, vmax)
        }
    }
}

/// Octagonal penetrometer on the z axis: prism of inradius r above z_b = apex + tip_length,
/// octagonal pyramid from z_b down to the apex (Fig. 5.2b).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Penetrometer {
    pub inradius: f64,
    pub tip_length: f64,
    pub apex_z: f64,
    /// Vertical speed [m/s] (negative = in).
    pub v: f64,
}

impl Penetrometer {
    /// Circumradius of the octagon [m].
    pub fn circumradius(&self) -> f64 {
        self.inradius / (PI / 8.0).cos()
    }
    /// Half side s/2 of the octagon [m] (s = 2 r tan 22.5 deg).
    fn half_side(&self) -> f64 {
        self.inradius * (PI / 8.0).tan()
    }

    /// Signed distance from `p` to the surface (negative inside) and the outward unit normal
    /// at the closest point.
    pub fn signed_distance(&self, p: Vec3) -> (f64, Vec3) {
        // Fold the azimuth into [0, 22.5 deg] around face 0 (normal +x): by the 8-fold
        // dihedral symmetry the closest feature is then on face 0 of the prism or the tip.
        let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
        let theta = p[1].atan2(p[0]);
        let sector = (theta / (PI / 4.0)).round();
        let mut t = theta - sector * PI / 4.0;
        let flip = t < 0.0;
        if flip {
            t = -t;
        }
        let q = [rho * t.cos(), rho * t.sin(), p[2]];
        let (r, hs, zb, za) = (
            self.inradius,
            self.half_side(),
            self.apex_z + self.tip_length,
            self.apex_z,
        );
        // Outward normal of pyramid face 0: perpendicular to the slope (r, 0, tip).
        let l = (r * r + self.tip_length * self.tip_length).sqrt();
        let n_tip = [self.tip_length / l, 0.0, -r / l];
        let d_prism = q[0] - r;
        let d_tip = dot(sub(q, [0.0, 0.0, za]), n_tip);
        let (dist, nq) = if d_prism <= 0.0 && d_tip <= 0.0 {
            // Inside a convex solid the nearest face is the one whose plane is nearest.
            if d_prism >= d_tip {
                (d_prism, [1.0, 0.0, 0.0])
            } else {
                (d_tip, n_tip)
            }
        } else {
            let rect = [r, q[1].clamp(-hs, hs), q[2].max(zb)];
            let tri = closest_on_triangle(q, [0.0, 0.0, za], [r, -hs, zb], [r, hs, zb]);
            let (dr, dt) = (norm(sub(q, rect)), norm(sub(q, tri)));
            let (c, d) = if dr <= dt { (rect, dr) } else { (tri, dt) };
            let n = if d > 0.0 {
                scale(sub(q, c), 1.0 / d)
            } else {
                [1.0, 0.0, 0.0]
            };
            (d, n)
        };
        // Unfold the normal.
        let ny = if flip { -nq[1] } else { nq[1] };
        let a = sector * PI / 4.0;
        let (s, c) = a.sin_cos();
        (dist, [c * nq[0] - s * ny, s * nq[0] + c * ny, nq[2]])
    }
}

/// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return [a[0] + v * ab[0], a[1] + v * ab[1], a[2] + v * ab[2]];
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return [a[0] + w * ac[0], a[1] + w * ac[1], a[2] + w * ac[2]];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return [
            b[0] + w * (c[0] - b[0]),
            b[1] + w * (c[1] - b[1]),
            b[2] + w * (c[2] - b[2]),
        ];
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    [
        a[0] + ab[0] * v + ac[0] * w,
        a[1] + ab[1] * v + ac[1] * w,
        a[2] + ab[2] * v + ac[2] * w,
    ]
}

/// All walls of a run.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Walls {
    pub bottom: Option<f64>,
    pub top: Option<TopWall>,
    pub side: Side,
    pub penetrometer: Option<Penetrometer>,
}

/// One wall contact seen from the particle: overlap, unit normal towards the wall, wall
/// velocity.
#[derive(Clone, Copy, Debug)]
pub struct WallGap {
    pub delta: f64,
    pub n: Vec3,
    pub v_wall: Vec3,
}

impl Walls {
    /// The wall gap of a sphere (centre x, radius r) for wall slot `slot`, if the wall exists
    /// and is near enough to matter (`reach` = how far apart still counts, for adhesion).
    #[inline]
    pub fn gap(&self, slot: usize, x: Vec3, r: f64, reach: f64) -> Option<WallGap> {
        let g = match slot {
            BOTTOM => {
                let z0 = self.bottom?;
                WallGap {
                    delta: r - (x[2] - z0),
                    n: [0.0, 0.0, -1.0],
                    v_wall: [0.0; 3],
                }
            }
            TOP => {
                let t = self.top.as_ref()?;
                if t.hole_radius > 0.0 {
                    return Self::holed_plate(t, x, r, reach);
                }
                WallGap {
                    delta: r - (t.z - x[2]),
                    n: [0.0, 0.0, 1.0],
                    v_wall: [0.0, 0.0, t.v],
                }
            }
            PENETROMETER => {
                let p = self.penetrometer.as_ref()?;
                let rho2 = x[0] * x[0] + x[1] * x[1];
                let far = p.circumradius() + r + reach;
                if rho2 > far * far || x[2] + r + reach < p.apex_z {
                    return None;
                }
                let (d, n_out) = p.signed_distance(x);
                WallGap {
                    delta: r - d,
                    n: scale(n_out, -1.0),
                    v_wall: [0.0, 0.0, p.v],
                }
            }
            s => match &self.side {
                Side::None => return None,
                Side::Cylinder { radius } => {
                    if s != SIDE0 {
                        return None;
                    }
                    // Out of reach (delta < -reach) without the square root and divisions.
                    let inner = radius - r - reach;
                    let rho2 = x[0] * x[0] + x[1] * x[1];
                    if inner > 0.0 && rho2 < inner * inner {
                        return None;
                    }
                    let rho = rho2.sqrt();
                    if rho == 0.0 {
                        return None;
                    }
                    WallGap {
                        delta: r - (radius - rho),
                        n: [x[0] / rho, x[1] / rho, 0.0],
                        v_wall: [0.0; 3],
                    }
                }
                Side::Box { min, max } => {
                    let k = s - SIDE0;
                    let (axis, lower) = (k / 2, k.is_multiple_of(2));
                    let (dist, sign) = if lower {
                        (x[axis] - min[axis], -1.0)
                    } else {
                        (max[axis] - x[axis], 1.0)
                    };
                    let mut n = [0.0; 3];
                    n[axis] = sign;
                    WallGap {
                        delta: r - dist,
                        n,
                        v_wall: [0.0; 3],
                    }
                }
            },
        };
        (g.delta >= -reach).then_some(g)
    }

    /// The top wall once it has a hole: a plate of zero thickness at z = t.z with a hole on
    /// the axis, a regular [`HOLE_SIDES`]-gon with its vertices on the circle of
    /// `hole_radius` (the first on +x: LIGGGHTS's plate mesh has the same hole), touched from
    /// below or above (sand produced through the hole can settle on it, Ch. 6), the hole's rim
    /// an edge. The gap is the distance from the centre to the nearest point of the plate (the
    /// plane outside the hole, or the rim).
    fn holed_plate(t: &TopWall, x: Vec3, r: f64, reach: f64) -> Option<WallGap> {
        let dz = x[2] - t.z;
        let (dist, n) = match hole_rim(t.hole_radius, x[0], x[1]) {
            None => (dz.abs(), [0.0, 0.0, if dz > 0.0 { -1.0 } else { 1.0 }]),
            Some(q) => {
                let d = [q[0] - x[0], q[1] - x[1], -dz];
                let l = norm(d);
                if l == 0.0 {
                    return None;
                }
                (l, scale(d, 1.0 / l))
            }
        };
        let delta = r - dist;
        (delta >= -reach).then_some(WallGap {
            delta,
            n,
            v_wall: [0.0, 0.0, t.v],
        })
    }

    /// How far any wall surface has moved since `earlier` [m]: the top wall and the
    /// penetrometer travel along z; any other change (a wall added, removed or reshaped) is
    /// infinitely far. A sphere farther than `reach + d` from every wall then is at least
    /// `reach + d - travel` from each now (the gap is 1-Lipschitz in the wall position).
    pub fn travel_since(&self, earlier: &Walls) -> f64 {
        let top = match (&self.top, &earlier.top) {
            (None, None) => 0.0,
            (Some(a), Some(b)) if a.hole_radius == b.hole_radius => (a.z - b.z).abs(),
            _ => return f64::INFINITY,
        };
        let pen = match (&self.penetrometer, &earlier.penetrometer) {
            (None, None) => 0.0,
            (Some(a), Some(b)) if (a.inradius, a.tip_length) == (b.inradius, b.tip_length) => {
                (a.apex_z - b.apex_z).abs()
            }
            _ => return f64::INFINITY,
        };
        let same_side = match (&self.side, &earlier.side) {
            (Side::None, Side::None) => true,
            (Side::Cylinder { radius: a }, Side::Cylinder { radius: b }) => a == b,
            (Side::Box { min: a0, max: a1 }, Side::Box { min: b0, max: b1 }) => {
                (a0, a1) == (b0, b1)
            }
            _ => false,
        };
        if self.bottom != earlier.bottom || !same_side {
            return f64::INFINITY;
        }
        top.max(pen)
    }

    /// The wall slots that exist, in slot order.
    pub fn active_slots(&self) -> Vec<usize> {
        let mut v = Vec::with_capacity(N_SLOTS);
        if self.bottom.is_some() {
            v.push(BOTTOM);
        }
        if self.top.is_some() {
            v.push(TOP);
        }
        match self.side {
            Side::None => {}
            Side::Cylinder { .. } => v.push(SIDE0),
            Side::Box { .. } => v.extend(SIDE0..SIDE0 + 4),
        }
        if self.penetrometer.is_some() {
            v.push(PENETROMETER);
        }
        v
    }

    /// True when the sphere centre is outside the container (a particle crossed a wall).
    pub fn outside(&self, x: Vec3) -> bool {
        if let Some(z0) = self.bottom {
            if x[2] < z0 {
                return true;
            }
        }
        if let Some(t) = &self.top {
            // A plate with a hole can be passed through the hole and touched from above.
            if x[2] > t.z && t.hole_radius <= 0.0 {
                return true;
            }
        }
        match &self.side {
            Side::None => false,
            Side::Cylinder { radius } => x[0] * x[0] + x[1] * x[1] > radius * radius,
            Side::Box { min, max } => {
                x[0] < min[0] || x[0] > max[0] || x[1] < min[1] || x[1] > max[1]
            }
        }
    }
}

/// Sides of the regular polygon of the top wall's hole (see [`Walls::holed_plate`]).
pub const HOLE_SIDES: usize = 32;

/// Where (x, y) is inside the top wall's hole: the nearest point (x, y) of its rim. None:
/// outside the hole, under or over the plate. Inside a regular polygon the nearest rim point
/// lies on the edge of the point's own sector (between the rays through its two vertices).
fn hole_rim(hole_radius: f64, x: f64, y: f64) -> Option<[f64; 2]> {
    // beyond the circle through the vertices is beyond the polygon (no trigonometry for the
    // grains under the plate)
    if x * x + y * y >= hole_radius * hole_radius {
        return None;
    }
    let n = HOLE_SIDES as f64;
    let sector = 2.0 * PI / n;
    let k = (y.atan2(x).rem_euclid(2.0 * PI) / sector)
        .floor()
        .min(n - 1.0);
    let mid = (k + 0.5) * sector;
    if x * mid.cos() + y * mid.sin() >= hole_radius * (0.5 * sector).cos() {
        return None;
    }
    let (a0, a1) = (k * sector, (k + 1.0) * sector);
    let v0 = [hole_radius * a0.cos(), hole_radius * a0.sin()];
    let e = [
        hole_radius * a1.cos() - v0[0],
        hole_radius * a1.sin() - v0[1],
    ];
    let s =
        (((x - v0[0]) * e[0] + (y - v0[1]) * e[1]) / (e[0] * e[0] + e[1] * e[1])).clamp(0.0, 1.0);
    Some([v0[0] + s * e[0], v0[1] + s * e[1]])
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn holed_top_plate_from_below_above_and_at_the_rim() {
        let w = Walls {
            bottom: None,
            top: Some(TopWall {
                z: 1.0,
                v: 0.0,
                hole_radius: 0.5,
            }),
            side: Side::None,
            penetrometer: None,
        };
        let r = 0.1;
        // Below the plate, outside the hole: normal +z, overlap r - gap.
        let g = w.gap(TOP, [0.8, 0.0, 0.95], r, 0.0).unwrap();
        assert!((g.delta - 0.05).abs() < 1e-12 && g.n == [0.0, 0.0, 1.0]);
        // Above the plate (sand settled on it): normal -z.
        let g = w.gap(TOP, [0.0, 0.8, 1.04], r, 0.0).unwrap();
        assert!((g.delta - 0.06).abs() < 1e-12 && g.n == [0.0, 0.0, -1.0]);
        // Inside the hole, far from the rim: no contact.
        assert!(w.gap(TOP, [0.1, 0.0, 1.0], r, 0.0).is_none());
        // Inside the hole next to the rim, at the plate's height: the rim pushes inward. On
        // the +x axis (a vertex's ray) the nearest rim point is on the first edge, whose
        // normal is at a = pi/32: the distance is 0.05 cos(a).
        let a = PI / 32.0;
        let g = w.gap(TOP, [0.45, 0.0, 1.0], r, 0.0).unwrap();
        assert!((g.delta - (0.1 - 0.05 * a.cos())).abs() < 1e-12);
        assert!((g.n[0] - a.cos()).abs() < 1e-12 && (g.n[1] - a.sin()).abs() < 1e-12);
        // Diagonal to the rim: distance sqrt((0.03 cos a)^2 + 0.04^2).
        let g = w.gap(TOP, [0.47, 0.0, 1.04], r, 0.0).unwrap();
        let h = 0.03 * a.cos();
        let d = (h * h + 0.04 * 0.04).sqrt();
        assert!((g.delta - (0.1 - d)).abs() < 1e-12);
        assert!((g.n[0] - h * a.cos() / d).abs() < 1e-12 && (g.n[2] + 0.04 / d).abs() < 1e-12);
        // Mid-edge of the 32-gon: the rim is the apothem 0.5 cos(a) from the axis.
        let g = w
            .gap(TOP, [0.45 * a.cos(), 0.45 * a.sin(), 1.0], r, 0.0)
            .unwrap();
        assert!((g.delta - (0.1 - (0.5 * a.cos() - 0.45))).abs() < 1e-12);
        assert!((g.n[0] - a.cos()).abs() < 1e-12 && (g.n[1] - a.sin()).abs() < 1e-12);
        // Just outside the apothem but inside the circle, below the plate: the plane.
        let g = w
            .gap(TOP, [0.499 * a.cos(), 0.499 * a.sin(), 0.95], r, 0.0)
            .unwrap();
        assert!((g.delta - 0.05).abs() < 1e-12 && g.n == [0.0, 0.0, 1.0]);
        // Above a holed plate is not outside the container; above a plain piston it is.
        assert!(!w.outside([0.8, 0.0, 1.2]));
        let mut piston = w.clone();
        piston.top.as_mut().unwrap().hole_radius = 0.0;
        assert!(piston.outside([0.8, 0.0, 1.2]));
    }
    fn pen() -> Penetrometer {
        Penetrometer {
            inradius: 0.7e-3,
            tip_length: 1e-3,
            apex_z: 0.0,
            v: 0.0,
        }
    }
    #[test]
    fn octagon_faces_and_tip() {
        let p = pen();
        // On the +x face, 0.1 mm out, above the tip.
        let (d, n) = p.signed_distance([0.8e-3, 0.0, 5e-3]);
        assert!((d - 0.1e-3).abs() < 1e-12 && (n[0] - 1.0).abs() < 1e-12);
        // Same on the face at 45 degrees (symmetry).
        let c = (PI / 4.0).cos();
        let (d, n) = p.signed_distance([0.8e-3 * c, 0.8e-3 * c, 5e-3]);
        assert!((d - 0.1e-3).abs() < 1e-12 && (n[0] - c).abs() < 1e-12 && (n[1] - c).abs() < 1e-12);
        // Below the apex on the axis: the apex is the closest point.
        let (d, n) = p.signed_distance([0.0, 0.0, -0.2e-3]);
        assert!((d - 0.2e-3).abs() < 1e-12 && (n[2] + 1.0).abs() < 1e-12);
        // Inside the body: negative distance to the nearest face.
        let (d, _) = p.signed_distance([0.5e-3, 0.0, 5e-3]);
        assert!((d + 0.2e-3).abs() < 1e-12);
        // Out past a vertical edge (22.5 deg): distance to the edge line.
        let rc = p.circumradius();
        let a = PI / 8.0;
        let (d, _) = p.signed_distance([(rc + 1e-4) * a.cos(), (rc + 1e-4) * a.sin(), 5e-3]);
        assert!((d - 1e-4).abs() < 1e-10, "{d}");
    }
}
