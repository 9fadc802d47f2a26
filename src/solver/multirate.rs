//! Multi-rate stepping of the refinement levels (`numerics.multirate`, issue 16): level l
//! steps at `2ˡ Δt`, its own acoustic limit, instead of every level at the finest level's Δt.
//!
//! **Pair classes.** A pair (i, j) belongs to class `c = min(lᵢ, lⱼ)` and is evaluated every
//! `2ᶜ` substeps; a particle's kinematics, volume and constitutive update run every `2^{lᵢ}`
//! substeps over that step. Particles are stored level by level (finest first, kept by
//! removal), so the rows whose steps end at a substep are a prefix of the rows, and pass A
//! over them evaluates exactly the pairs of the classes that are due (an upper slot j > i has
//! `lⱼ ≥ lᵢ`, so its class is the row's level).
//!
//! **Integration: nested kick–drift–kick (r-RESPA).** With `a⁽ᶜ⁾ᵢ = F⁽ᶜ⁾ᵢ/mᵢ` the acceleration
//! from the pairs of class c (class 0 also holds the contact and body forces), a cycle of
//! `2^top` fine substeps of Δt (held for the cycle) does at substep k:
//!
//! `uᵢ ← uᵢ + ½Δt Σ_{c: 2ᶜ | k} 2ᶜ a⁽ᶜ⁾ᵢ` (the class steps that begin), `xᵢ ← xᵢ + Δt uᵢ`,
//! the forces of the classes whose steps end (`2ᶜ | k+1`), `uᵢ ← uᵢ + ½Δt Σ_{c: 2ᶜ | k+1} 2ᶜ a⁽ᶜ⁾ᵢ`.
//!
//! Every class-c impulse `±F·2ᶜΔt/2` is applied to both partners at the same instant, so
//! momentum is exact to round-off as in the single-rate step (and so is the support's
//! reaction, booked per class with the same weights); each class is a velocity-Verlet step
//! of its own length, so the scheme stays symmetric and stable within each level's acoustic
//! limit `C Δx_l/(c_L + |u|)` with `Δx_l = 2ˡ Δx₀`. A cycle is atomic to the caller: impacts end,
//! spheres launch and checkpoints are written at cycle ends, where every class's force is that
//! of the current positions.

use super::{time_step, Solver, StepError, StepInfo, World};
use crate::math::Vec3;
use crate::particles::Particles;
use rayon::prelude::*;

/// Most pair classes (levels) the multi-rate step handles: `case::MAX_LEVELS`.
pub const MAX_CLASSES: usize = 6;

/// The coarsest class of a multi-rate cycle for these particles: their largest level, when
/// they are stored level by level and there is more than one level; `None` otherwise (the
/// single-rate step applies).
pub(super) fn top_class(p: &Particles) -> Option<usize> {
    let lv = &p.level;
    let sorted = lv.windows(2).all(|w| w[0] <= w[1]);
    let top = lv.last().copied().unwrap_or(0) as usize;
    (sorted && top > 0).then_some(top.min(MAX_CLASSES - 1))
}

/// `start[c]`: the first row of level ≥ c (levels stored ascending), for c in 0..=MAX_CLASSES;
/// the rows of level c are `start[c]..start[c + 1]`.
pub(super) fn row_starts(level: &[u8]) -> [usize; MAX_CLASSES + 1] {
    let mut start = [level.len(); MAX_CLASSES + 1];
    for (c, s) in start.iter_mut().enumerate() {
        *s = level.partition_point(|&l| (l as usize) < c);
    }
    start
}

/// The coarsest class whose step begins at substep k of a cycle (`2ᶜ | k`), capped at `top`.
pub(super) fn opening_class(k: usize, top: usize) -> usize {
    if k == 0 {
        top
    } else {
        (k.trailing_zeros() as usize).min(top)
    }
}

/// The coarsest class whose step ends with substep k of a cycle (`2ᶜ | k + 1`), capped at `top`.
pub(super) fn closing_class(k: usize, top: usize) -> usize {
    ((k + 1).trailing_zeros() as usize).min(top)
}

/// `2ᶜ` as a float (exact).
#[inline]
fn weight(c: usize) -> f64 {
    (1u64 << c) as f64
}

impl Solver {
    /// One multi-rate cycle of `2^top` substeps of `factor` × the cycle's stable step
    /// ([`time_step::stable_dt_multirate`]), the module docs' scheme. The returned step is the
    /// cycle: `dt` its length, `substeps` its substeps, the contact figures those of its last
    /// substep, the removals summed.
    pub(super) fn advance_cycle(
        &mut self,
        world: &mut World,
        global_damping: f64,
        factor: f64,
        top: usize,
    ) -> Result<StepInfo, StepError> {
        let cycle = 1usize << top;
        let dt = time_step::stable_dt_multirate(&self.params, &self.contact, self.c_long, world) * factor;
        let n = world.particles.len();
        world.class_acceleration.resize(top, Vec::new());
        for a in world.class_acceleration.iter_mut() {
            a.resize(n, Vec3::zeros());
        }
        world.class_support_force.resize(top, Vec3::zeros());
        let mut total = StepInfo { substeps: 0, ..Default::default() };
        for k in 0..cycle {
            let info = self.substep(world, dt, global_damping, k, top)?;
            total = StepInfo {
                dt: total.dt + info.dt,
                substeps: total.substeps + 1,
                removed: total.removed + info.removed,
                rebuilt: total.rebuilt || info.rebuilt,
                shifted: total.shifted.max(info.shifted),
                ..info
            };
        }
        Ok(total)
    }

    /// Substep k of a cycle whose coarsest class is `top` (module docs), the stages of
    /// [`Solver::step_damped`] on the rows and pairs that are due.
    fn substep(
        &mut self,
        world: &mut World,
        dt: f64,
        global_damping: f64,
        k: usize,
        top: usize,
    ) -> Result<StepInfo, StepError> {
        let mut info = StepInfo { dt, ..Default::default() };
        let mut timer = super::outcome::StageTimer::start();
        let (gravity, rotation) = (self.params.gravity, self.contact.rotation);
        let (open, close) = (opening_class(k, top), closing_class(k, top));
        let opts = self.flux_options();
        // The positions at the start of each class step that begins (its mean velocities).
        self.ws.window_start.resize(top, Vec::new());
        for x0 in self.ws.window_start.iter_mut().take(open) {
            x0.clone_from(&world.particles.position);
        }
        opening_kick_and_drift(world, open, gravity, rotation, dt);
        timer.lap(&mut self.times.integrate);
        let nb_before = self.times.neighbours;
        let refreshed = self.refresh(world, Some(dt), false);
        info.rebuilt = refreshed.rebuilt;
        timer.lap(&mut self.times.geometry);
        self.times.geometry -= self.times.neighbours - nb_before;
        let time = world.time + dt;
        let p = &mut world.particles;
        let n = p.len();
        let start = row_starts(&p.level);
        let rows = start[close + 1];
        self.ws.grad.resize(n, crate::math::Mat3::zeros());
        self.ws.minv.resize(n, crate::math::Mat3::identity());
        let nb = self.neighbours.exact();
        // Level c's rows over their step 2ᶜΔt (exact in floating point), with the mean velocities
        // over that step, uᶜ = (x − x at the step's start)/2ᶜΔt (for c = 0 the velocity itself,
        // which the drift applied): sampling the fine neighbours' velocities at one instant of a
        // coarse step aliases their fast motion into the coarse stresses.
        let ws = &mut self.ws;
        for c in 0..=close {
            let h = dt * weight(c);
            let u = if c == 0 {
                &p.velocity[..]
            } else {
                let x0 = &ws.window_start[c - 1];
                ws.mean_velocity.resize(n, Vec3::zeros());
                ws.mean_velocity.par_iter_mut().enumerate().for_each(|(i, m)| *m = (p.position[i] - x0[i]) / h);
                &ws.mean_velocity[..]
            };
            super::kinematics::velocity_gradient_rows_into(
                &self.geometry,
                nb,
                &p.position,
                u,
                &mut p.volume,
                start[c]..start[c + 1],
                refreshed.volumes_pending,
                h,
                self.params.min_moment_det,
                &mut ws.grad,
                &mut ws.minv,
            );
        }
        timer.lap(&mut self.times.kinematics);
        let dt_of_level: [f64; MAX_CLASSES] = std::array::from_fn(|l| dt * weight(l));
        let ws = &mut self.ws;
        let (e, w) = (&mut ws.errors, &mut ws.plastic_inc);
        match super::constitutive::update_rows(&self.material, rows, &dt_of_level, &ws.grad, p, e, w) {
            Ok(work) => world.energy.plastic_work += work,
            Err((i, error)) => return Err(StepError::Constitutive { id: p.id[i], error, time }),
        }
        timer.lap(&mut self.times.constitutive);
        let power = super::fluxes::class_forces_into(
            &self.geometry,
            nb,
            p,
            &ws.grad,
            &ws.minv,
            opts,
            &start,
            close,
            &mut ws.flux,
            &mut ws.force,
            &mut ws.class_force,
        );
        for (c, pw) in power.iter().enumerate().take(close + 1) {
            let h = dt * weight(c);
            world.energy.flux_dissipation -= h * pw[0];
            world.energy.flux_reconstruction -= h * pw[1];
        }
        self.body_and_contact_forces(world, dt, global_damping, &mut info, &mut timer);
        closing_kick(
            world,
            &self.ws.force,
            &self.ws.class_force,
            close,
            self.params.velocity_constraint,
            gravity,
            rotation,
            dt,
        );
        world.time = time;
        world.steps += 1;
        timer.lap(&mut self.times.integrate);
        self.check_state(world)?;
        info.removed = super::removal::remove_failed(self, world)? as u32;
        timer.lap(&mut self.times.removal);
        Ok(info)
    }
}

/// The opening half kicks of the classes `0..=open` whose steps begin, then the drift:
/// `uᵢ ← uᵢ + ½Δt (a⁽⁰⁾ᵢ + Σ_{c=1..=open} 2ᶜ a⁽ᶜ⁾ᵢ)` (terms added in class order), `xᵢ ← xᵢ + Δt uᵢ`;
/// the support's impulse with the same weights; the spheres (class 0) as in the single-rate step.
fn opening_kick_and_drift(world: &mut World, open: usize, gravity: Vec3, rotation: bool, dt: f64) {
    let p = &mut world.particles;
    let a0 = &world.acceleration;
    let ac = &world.class_acceleration;
    p.velocity.par_iter_mut().zip(p.position.par_iter_mut()).zip(p.fixed.par_iter()).enumerate().for_each(
        |(i, ((v, x), &fixed))| {
            if fixed {
                *v = Vec3::zeros();
            } else {
                let mut a = a0[i];
                for (c, acc) in ac.iter().enumerate().take(open) {
                    a += acc[i] * weight(c + 1);
                }
                *v += a * (0.5 * dt);
                *x += *v * dt;
            }
        },
    );
    let mut r = world.support_force;
    for (c, rc) in world.class_support_force.iter().enumerate().take(open) {
        r += rc * weight(c + 1);
    }
    world.support_impulse += r * (0.5 * dt);
    for e in world.erodents.iter_mut() {
        e.kick(gravity, rotation, dt);
        e.sphere.position += e.sphere.velocity * dt;
    }
}

/// The closing half kicks of the classes `0..=close` whose steps end, with their new forces:
/// `a⁽⁰⁾ᵢ = (fᵢ/mᵢ) ∘ mask` (internal class-0, body and contact forces), `a⁽ᶜ⁾ᵢ = (F⁽ᶜ⁾ᵢ/mᵢ) ∘ mask`,
/// `uᵢ ← uᵢ + ½Δt (a⁽⁰⁾ᵢ + Σ_{c=1..=close} 2ᶜ a⁽ᶜ⁾ᵢ)`; the support's reaction per class (fixed
/// order) and its impulse; the spheres' kicks.
#[allow(clippy::too_many_arguments)]
fn closing_kick(
    world: &mut World,
    force: &[Vec3],
    class_force: &[[Vec3; MAX_CLASSES]],
    close: usize,
    mask: Vec3,
    gravity: Vec3,
    rotation: bool,
    dt: f64,
) {
    let p = &mut world.particles;
    let n = p.len();
    world.acceleration.resize(n, Vec3::zeros());
    let (fixed, mass) = (&p.fixed, &p.mass);
    let a0 = &mut world.acceleration;
    let ac = &mut world.class_acceleration;
    // Class accelerations first (rows in parallel per class), then the kicks.
    for (c, acc) in ac.iter_mut().enumerate().take(close) {
        acc.resize(n, Vec3::zeros());
        acc.par_iter_mut().enumerate().for_each(|(i, a)| {
            *a = if fixed[i] { Vec3::zeros() } else { (class_force[i][c + 1] / mass[i]).component_mul(&mask) };
        });
    }
    let ac = &world.class_acceleration;
    a0.par_iter_mut().zip(p.velocity.par_iter_mut()).enumerate().for_each(|(i, (a, v))| {
        if fixed[i] {
            *a = Vec3::zeros();
            *v = Vec3::zeros();
        } else {
            *a = (force[i] / mass[i]).component_mul(&mask);
            let mut k = *a;
            for (c, acc) in ac.iter().enumerate().take(close) {
                k += acc[i] * weight(c + 1);
            }
            *v += k * (0.5 * dt);
        }
    });
    let reaction = crate::par::chunked_sum_vec3(n, |i| if fixed[i] { force[i] } else { Vec3::zeros() });
    world.support_force = reaction;
    let mut r = reaction;
    for (k, slot) in world.class_support_force.iter_mut().enumerate().take(close) {
        let c = k + 1;
        let rc = crate::par::chunked_sum_vec3(n, |i| if fixed[i] { class_force[i][c] } else { Vec3::zeros() });
        *slot = rc;
        r += rc * weight(c);
    }
    world.support_impulse += r * (0.5 * dt);
    for e in world.erodents.iter_mut() {
        e.kick(gravity, rotation, dt);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_class_steps_begin_and_end_every_power_of_two_substeps() {
        // top = 2: a cycle of 4; class 2 opens at 0 and closes after 3, class 1 at 0, 2 / 1, 3.
        let opens: Vec<usize> = (0..4).map(|k| opening_class(k, 2)).collect();
        let closes: Vec<usize> = (0..4).map(|k| closing_class(k, 2)).collect();
        assert_eq!(opens, [2, 0, 1, 0]);
        assert_eq!(closes, [0, 1, 0, 2]);
        // Over a cycle each class opens and closes 2^(top − c) times.
        for top in 1..MAX_CLASSES {
            let cycle = 1usize << top;
            for c in 0..=top {
                let o = (0..cycle).filter(|&k| opening_class(k, top) >= c).count();
                let e = (0..cycle).filter(|&k| closing_class(k, top) >= c).count();
                assert_eq!((o, e), (cycle >> c, cycle >> c), "top {top}, class {c}");
            }
        }
    }

    #[test]
    fn row_starts_split_level_sorted_rows() {
        let lv = [0u8, 0, 0, 1, 1, 2];
        let s = row_starts(&lv);
        assert_eq!(&s[..4], &[0, 3, 5, 6]);
        assert!(s[4..].iter().all(|&x| x == 6));
    }
}
