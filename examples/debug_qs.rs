use fvpm::case;
use fvpm::run::setup;
use fvpm::solver::{Solver, World};
fn main() {
    let c = case::quickstart().unwrap();
    let mat = setup::load_material(&c, None, "q").unwrap();
    let mut w = World { particles: setup::target_spec(&c).build(), ..Default::default() };
    let mut s = Solver::new(setup::solver_params(&c, &mat), mat.clone(), setup::contact_params(&c, &mat), &mut w);
    let p = &w.particles;
    let bad: Vec<usize> = (0..p.len()).filter(|&i| !p.volume[i].is_finite() || p.volume[i] <= 0.0).collect();
    println!("n {} bad volumes at init {:?}", p.len(), &bad[..bad.len().min(10)]);
    for st in 0..3 {
        let dt = s.stable_dt(&w);
        let r = s.step(&mut w, dt);
        let p = &w.particles;
        let bad: Vec<usize> = (0..p.len()).filter(|&i| !p.volume[i].is_finite()).collect();
        let i = 2124.min(p.len() - 1);
        println!(
            "step {st} dt {dt:e} ok {} badV {:?} p2124 x {:?} v {:?} V {:e} m {:e} lvl {} fixed {} damp {}",
            r.is_ok(),
            &bad[..bad.len().min(5)],
            p.position[i],
            p.velocity[i],
            p.volume[i],
            p.mass[i],
            p.level[i],
            p.fixed[i],
            p.damping[i]
        );
        if let Err(e) = r {
            println!("{e}");
            let nb = s.neighbours.exact();
            let g = &s.geometry;
            let i = bad[0];
            println!(
                "self {:e} bv {:?} ba {:e} arcs {}",
                g.self_scalar[i], g.boundary_vector[i], g.boundary_area[i], g.arcs[i]
            );
            for sl in nb.range(i) {
                let m = nb.mirror[sl] as usize;
                let j = nb.index[sl] as usize;
                if !g.scalar_on[m].is_finite() || !g.gamma_on[m].iter().all(|v| v.is_finite()) {
                    println!(
                        "sphere {j} lvl {} x {:?} h {:e} slot for i: S {:e} G {:?} self {:e} arcs {}",
                        w.particles.level[j],
                        w.particles.position[j],
                        w.particles.support_radius[j],
                        g.scalar_on[m],
                        g.gamma_on[m],
                        g.self_scalar[j],
                        g.arcs[j]
                    );
                }
            }
            let j = 2449usize;
            let pj = &w.particles;
            for sl in nb.range(j) {
                let k = nb.index[sl] as usize;
                let d = (pj.position[k] - pj.position[j]).norm();
                let (h, hk) = (pj.support_radius[j], pj.support_radius[k]);
                let t = (d * d + h * h - hk * hk) / (2.0 * d);
                println!(
                    "  k {k} d/h {:.17} hk/h {:.3} t/h {:.17} full {} inside {}",
                    d / h,
                    hk / h,
                    t / h,
                    d + h <= hk,
                    d + hk <= h
                );
            }
            for sl in nb.range(i) {
                if !g.scalar_on[sl].is_finite() || !g.gamma_on[sl].iter().all(|v| v.is_finite()) {
                    println!("slot {sl} nbr {} S {:e} G {:?}", nb.index[sl], g.scalar_on[sl], g.gamma_on[sl]);
                }
            }
            break;
        }
    }
}
#[allow(dead_code)]
fn unused() {}
