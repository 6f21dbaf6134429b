//! The per-frame queries (the window calls them every frame) allocate nothing once warm: every
//! heap allocation in the process is counted while they run. One test in its own binary, so no
//! other test allocates meanwhile.

mod common;
use common::*;
use geometry::collide::mesh::{MeshCollider, MeshContact};
use geometry::collide::pair::{MeshPair, PairReport};
use geometry::collide::sdf::{SdfCollider, SdfContact};
use geometry::grid::Interp;
use geometry::grid::bake::bake;
use geometry::mesh::adjacency::Adjacency;
use geometry::sign::SignMethod;
use geometry::smooth::taubin::{Mode, Smoother};
use geometry::{GridSpec, MeshDistance, Placement};
use glam::Vec3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is passed on to the system allocator unchanged; the counter is a side effect.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made while `f` runs.
fn allocations(mut f: impl FnMut()) -> usize {
    ALLOCATIONS.store(0, Ordering::Relaxed);
    COUNTING.store(true, Ordering::Relaxed);
    f();
    COUNTING.store(false, Ordering::Relaxed);
    ALLOCATIONS.swap(0, Ordering::Relaxed)
}

#[test]
fn per_frame_queries_allocate_nothing_once_warm() {
    // The counter sees allocations.
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 10]))), 1);
    let a = load("armadillo.off");
    let grid = bake(
        &MeshDistance::new(&a, SignMethod::Auto),
        GridSpec::for_bounds(&a.bounds(), 40, None).unwrap(),
        true,
        &|_| {},
    );
    let mut rng = Rng::new(3);
    for b_name in ["sphere_162.off", "cube_7526.off", "suzanne.obj"] {
        let b = load(b_name);
        // Placements across A's surface (contact), inside and far away (no overlap).
        let mut placements: Vec<Placement> = (0..6)
            .map(|_| {
                let v = a.positions[(rng.next_u64() % a.vertex_count() as u64) as usize];
                let scale = 0.3 * a.bounds().diagonal() / b.bounds().diagonal();
                let rotation_deg = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 360.0;
                Placement::from_degrees(scale, rotation_deg, v - b.bounds().centre())
            })
            .collect();
        placements.push(Placement { translation: Vec3::splat(1e4), ..Default::default() });
        let mut mc = MeshCollider::new(&a, &b, SignMethod::Auto);
        let mut sc = SdfCollider::new(grid.clone(), a.bounds(), &b);
        let (mut m, mut s, mut inside) = (MeshContact::default(), SdfContact::default(), 0);
        let mut frames = || {
            for pl in &placements {
                mc.query(pl, &mut m);
                sc.query(pl, Interp::Trilinear, 1.0, &mut s);
                inside += m.b_in_a.len() + m.a_in_b.len() + s.b_in_a.len();
                sc.query(pl, Interp::Idw, 1.0, &mut s);
                // The surfaces' distance on the collider's trees (its scratch kept warm).
                inside += mc.distance(pl).is_some() as usize;
            }
        };
        // The first frames size the buffers; the same frames again must not.
        frames();
        assert_eq!(allocations(&mut frames), 0, "{b_name}");
        assert!(inside > 0, "{b_name}: no contact, the buffers were never filled");
        // The pair's distance, depth and contacts (the window's distance option), on a pool
        // thread as the Taubin steps below.
        let mut pair = MeshPair::new(&a, &b, SignMethod::Auto);
        let mut report = PairReport::default();
        let (mut deep, mut contacts) = (0, 0);
        let mut queries = || {
            for pl in &placements {
                pair.query_into(pl, &mut report);
                deep += (report.depth > 0.0) as usize;
                contacts += report.contacts.len();
            }
        };
        let got = rayon::scope(|_| {
            queries();
            queries();
            allocations(&mut queries)
        });
        assert_eq!(got, 0, "{b_name}: pair queries");
        assert!(deep > 0 && contacts > 0, "{b_name}: no depth, the depth's buffers were never filled");
    }
    let bunny = load("bunny.off");
    let mut smoother = Smoother::new(&bunny.positions, Adjacency::from_mesh(&bunny));
    let mut steps = || {
        for mode in [Mode::Shrink, Mode::Inflate, Mode::Taubin] {
            smoother.step(mode, 0.5, -0.53);
        }
    };
    // On a pool thread: from outside, rayon hands every job to the pool through a shared queue
    // that allocates a block every few dozen jobs (amortised, and rayon's); inside, the splits
    // go to the thread's own deque, which the first steps size.
    let got = rayon::scope(|_| {
        steps();
        allocations(&mut steps)
    });
    assert_eq!(got, 0, "Taubin steps");
}
