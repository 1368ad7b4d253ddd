//! Property tests of the geometric kernels (issue 17), each against an independent reference:
//! - the closest point of a triangle (Ericson's Voronoi-region walk) against the closed form — the
//!   plane's foot when it falls inside, else the nearest of the three segments;
//! - a mesh's shared edges and vertices: each non-coplanar shared edge is owned by exactly one of its
//!   triangles, a coplanar one by none, a boundary edge by its own, every vertex by at most one; and a
//!   sphere near a random height field never keeps two contacts at one point;
//! - the cell grid's pair list against the brute-force search of all pairs, for random polydisperse
//!   clouds in boxes of three independent sides (overlaps, clusters, radii over a factor of 5).

mod common;

use common::*;
use glam::DVec3;
use proptest::prelude::*;
use soilbin_dem::neighbor::Neighbours;
use soilbin_dem::*;
use std::collections::{HashMap, HashSet};

fn v3() -> impl Strategy<Value = DVec3> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

/// Distance from `p` to segment `a b`.
fn to_segment(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    (p - (a + t * ab)).length()
}

/// Distance from `p` to the triangle, in closed form, and whether the plane's foot is inside.
fn to_triangle(p: DVec3, [a, b, c]: [DVec3; 3]) -> (f64, bool) {
    let n = (b - a).cross(c - a).normalize();
    let foot = p - (p - a).dot(n) * n;
    // barycentric signs of the foot: inside when on the inner side of all three edges
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|&(u, v)| (v - u).cross(foot - u).dot(n) >= 0.0);
    if inside {
        ((p - a).dot(n).abs(), true)
    } else {
        let d = to_segment(p, a, b)
            .min(to_segment(p, b, c))
            .min(to_segment(p, c, a));
        (d, false)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn the_closest_point_of_a_triangle_is_the_nearest(a in v3(), b in v3(), c in v3(), p in v3(),
                                                       scale in 1e-4..10.0f64) {
        let tri = [a * scale, b * scale, c * scale];
        let p = p * 2.0 * scale;
        let area = (tri[1] - tri[0]).cross(tri[2] - tri[0]).length();
        let longest = (tri[1] - tri[0]).length().max((tri[2] - tri[1]).length()).max((tri[0] - tri[2]).length());
        // well-formed: not a sliver (the mesh drops degenerate triangles)
        prop_assume!(area > 1e-3 * longest * longest);
        let (mesh, report) = TriangleMesh::from_triangles(&[tri]).unwrap();
        prop_assert_eq!(report.degenerate_dropped, 0);
        let (d_ref, inside) = to_triangle(p, tri);
        prop_assume!(d_ref > 1e-9 * scale);
        let sp = mesh.closest(0, p).expect("a lone triangle's every feature can touch");
        let d = (p - sp.point).length();
        let tol = 1e-9 * scale;
        prop_assert!((d - d_ref).abs() <= tol, "distance {} vs the closed form's {}", d, d_ref);
        // the point lies on the triangle, and the normal points from it to the centre
        prop_assert!(to_triangle(sp.point, tri).0 <= tol);
        prop_assert!((sp.normal - (p - sp.point) / d).length() <= 1e-9);
        // a face contact exactly when the plane's foot is inside (clear of the boundary)
        let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
        let foot = p - (p - tri[0]).dot(n) * n;
        let clearance = to_segment(foot, tri[0], tri[1])
            .min(to_segment(foot, tri[1], tri[2]))
            .min(to_segment(foot, tri[2], tri[0]));
        if clearance > 1e-6 * scale {
            prop_assert_eq!(sp.location == Location::Face, inside, "{:?}", sp.location);
        }
    }
}

/// A height field of `nx × ny` cells of 10 mm, two triangles a cell, heights `h` (m) at the nodes.
fn height_field(nx: usize, ny: usize, h: &[f64]) -> Vec<[DVec3; 3]> {
    let node =
        |i: usize, j: usize| DVec3::new(0.01 * i as f64, 0.01 * j as f64, h[j * (nx + 1) + i]);
    let mut tris = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (
                node(i, j),
                node(i + 1, j),
                node(i + 1, j + 1),
                node(i, j + 1),
            );
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    tris
}

fn field() -> impl Strategy<Value = (usize, usize, Vec<f64>, bool)> {
    (1usize..5, 1usize..5, any::<bool>()).prop_flat_map(|(nx, ny, flat)| {
        let n = (nx + 1) * (ny + 1);
        (
            Just(nx),
            Just(ny),
            prop::collection::vec(-0.004..0.004f64, n),
            Just(flat),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn shared_edges_and_vertices_have_one_owner((nx, ny, h, flat) in field(),
                                                 centres in prop::collection::vec(v3(), 20)) {
        let h: Vec<f64> = if flat { vec![0.0; h.len()] } else { h };
        let (mesh, _) = TriangleMesh::from_triangles(&height_field(nx, ny, &h)).unwrap();
        let idx = mesh.indices();
        let mut edges: HashMap<(u32, u32), Vec<(usize, usize)>> = HashMap::new();
        for (t, tri) in idx.iter().enumerate() {
            for e in 0..3 {
                let (a, b) = (tri[e], tri[(e + 1) % 3]);
                edges.entry((a.min(b), a.max(b))).or_default().push((t, e));
            }
        }
        for (key, owners) in &edges {
            let active = owners.iter().filter(|&&(t, e)| mesh.edge_active(t, e)).count();
            match owners.as_slice() {
                [_] => prop_assert_eq!(active, 1, "boundary edge {:?}", key),
                [(s, _), (t, _)] => {
                    let coplanar = mesh.normal(*s).dot(mesh.normal(*t)).abs() > 1.0 - 1e-10;
                    prop_assert_eq!(active, usize::from(!coplanar), "shared edge {:?}", key);
                }
                _ => prop_assert!(false, "a height field has no edge of three triangles"),
            }
        }
        let mut vertex_owners: HashMap<u32, usize> = HashMap::new();
        for (t, tri) in idx.iter().enumerate() {
            for (k, v) in tri.iter().enumerate() {
                if mesh.vertex_active(t, k) {
                    *vertex_owners.entry(*v).or_default() += 1;
                }
            }
        }
        prop_assert!(vertex_owners.values().all(|&n| n == 1), "{:?}", vertex_owners);
        // a sphere of 3 mm above the field: after resolving, no two contacts at one point
        let features: Vec<u32> = (0..mesh.len() as u32).collect();
        for c in centres {
            let x = DVec3::new(0.005 * nx as f64 * (1.0 + c.x), 0.005 * ny as f64 * (1.0 + c.y), 0.002 + 0.003 * c.z.abs());
            let mut points: Vec<Option<SurfacePoint>> = features
                .iter()
                .map(|&f| mesh.closest(f, x).filter(|sp| (x - sp.point).length() < 0.003))
                .collect();
            let mut history = vec![ContactHistory::default(); features.len()];
            mesh.resolve(&features, &mut points, &mut history);
            let kept: Vec<DVec3> = points.iter().flatten().map(|sp| sp.point).collect();
            for (i, a) in kept.iter().enumerate() {
                for b in &kept[i + 1..] {
                    prop_assert!((*a - *b).length() > 1e-12, "two contacts at {:?} for a centre at {:?}", a, x);
                }
            }
        }
    }
}

fn cloud() -> impl Strategy<Value = (Vec<(DVec3, f64)>, f64)> {
    // each side of the box drawn on its own, so that the grid's axes come in every order (the axis
    // with the fewest cells varies fastest)
    let sides = (0.01..0.2f64, 0.01..0.2f64, 0.01..0.2f64);
    (2usize..250, 1.0..5.0f64, sides, 0.0..0.5f64).prop_flat_map(
        |(n, spread, (sx, sy, sz), skin)| {
            let r_min = 1e-3;
            (
                prop::collection::vec(
                    (
                        (0.0..sx, 0.0..sy, 0.0..sz).prop_map(|(x, y, z)| DVec3::new(x, y, z)),
                        r_min..r_min * spread,
                    ),
                    n,
                ),
                Just(skin * r_min),
            )
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn the_cell_grid_lists_exactly_the_pairs_a_brute_force_search_finds((cloud, skin) in cloud(),
                                                                         gap in prop_oneof![Just(0.0), 0.0..5e-4f64]) {
        let s = setup(
            Material::from_shear(2650.0, 1.0e7, 0.3).unwrap(),
            interaction(0.5, 0.5, 0.1, 0.0),
        );
        let mut p = Particles::default();
        for (x, r) in &cloud {
            p.push(&ParticleSpec::at_rest(s.particle, *r, *x), &s.mats).unwrap();
        }
        let mut nb = Neighbours::new(skin, gap, 0.0);
        nb.rebuild(&mut p, &[]);
        let pl = &nb.pairs;
        let mut listed = HashSet::new();
        for k in 0..pl.len() {
            let (a, b) = (p.id[pl.first_of(k)], p.id[pl.second[k] as usize]);
            prop_assert!(listed.insert((a.min(b), a.max(b))), "pair ({}, {}) listed twice", a, b);
        }
        let mut brute = HashSet::new();
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let reach = p.radius[i] + p.radius[j] + gap + skin;
                if (p.position[j] - p.position[i]).length_squared() < reach * reach {
                    brute.insert((p.id[i].min(p.id[j]), p.id[i].max(p.id[j])));
                }
            }
        }
        let missing: Vec<_> = brute.difference(&listed).collect();
        let extra: Vec<_> = listed.difference(&brute).collect();
        prop_assert!(missing.is_empty(), "pairs within reach not listed: {:?}", missing);
        prop_assert!(extra.is_empty(), "pairs listed beyond reach: {:?}", extra);
    }
}
