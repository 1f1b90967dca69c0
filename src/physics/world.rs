//! The rapier2d world of a scenario: every UAV a dynamic ball (body radius rho, mass M, no
//! gravity, no damping, rotation locked, never asleep, CCD on), every obstacle a fixed ball of its
//! radius (a kinematic one when it moves). rapier works in `f32`; positions and velocities cross the boundary here.

use crate::error::{Error, Result};
use crate::model::VelocityClamp;
use crate::physics::contacts::Body;
use crate::scenario::{ObstacleSpec, Scenario};
use rapier2d::prelude::{
    ActiveEvents, ColliderBuilder, ColliderHandle, IntegrationParameters, PhysicsWorld,
    RigidBodyBuilder, RigidBodyHandle, Vector,
};
use std::collections::HashMap;

/// Material and solver settings of the co-simulation (not part of the scenario file: they only
/// shape what happens *after* a contact, which the fast simulator does not model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicsSettings {
    /// Coefficient of restitution of every body, in [0, 1] (0.5: UAVs bounce off).
    pub restitution: f64,
    /// Coulomb friction coefficient (>= 0).
    pub friction: f64,
    /// rapier solver substeps per step (`num_solver_iterations`, >= 1; default 1). Positions then
    /// advance in that many sub-intervals of `dt / n` with the same velocity: the contact-free
    /// motion is `x + dt v` either way, but each substep adds `f32` roundings (4 substeps:
    /// 5.5e-4 m instead of 3.6e-5 m difference to the fast simulator over the paper flight)
    /// while a ball meeting a ball needs no substeps.
    pub solver_iterations: usize,
    /// Continuous collision detection on the UAV bodies.
    pub ccd: bool,
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        Self {
            restitution: 0.5,
            friction: 0.3,
            solver_iterations: 1,
            ccd: true,
        }
    }
}

impl PhysicsSettings {
    /// Rejects out-of-range settings with a message naming the flag.
    pub fn check(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.restitution) {
            return Err(Error::Usage(format!(
                "--restitution must be in [0, 1], got {}",
                self.restitution
            )));
        }
        if !self.friction.is_finite() || self.friction < 0.0 {
            return Err(Error::Usage(format!(
                "--friction must be a finite number >= 0, got {}",
                self.friction
            )));
        }
        if !(1..=64).contains(&self.solver_iterations) {
            return Err(Error::Usage(format!(
                "--solver-iterations must be in 1..=64, got {}",
                self.solver_iterations
            )));
        }
        Ok(())
    }
}

/// A built world and the handles of its bodies.
pub struct UavWorld {
    pub world: PhysicsWorld,
    /// World point (m) at rapier's origin, see [`origin`].
    pub origin: [f64; 2],
    /// UAV bodies, in scenario order.
    pub uavs: Vec<RigidBodyHandle>,
    /// Obstacle bodies, in list order.
    pub obstacles: Vec<RigidBodyHandle>,
    /// Which body each collider belongs to.
    pub colliders: HashMap<ColliderHandle, Body>,
}

/// The point (m) placed at rapier's origin: the centre of the box around every start, target
/// and obstacle. rapier stores `f32` positions, whose spacing doubles with every power of two
/// of the coordinate; centring the scene halves the rounding of the paper flight (coordinates
/// within +-11 m instead of 0..20 m).
pub fn origin(sc: &Scenario, obstacles: &[ObstacleSpec]) -> [f64; 2] {
    let pts = sc
        .uavs
        .iter()
        .flat_map(|u| [u.start, u.target])
        .chain(obstacles.iter().map(|o| o.center));
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pts {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    // Rounded to a whole metre so that the shift itself is exact.
    [
        ((lo[0] + hi[0]) / 2.0).round(),
        ((lo[1] + hi[1]) / 2.0).round(),
    ]
}

/// A velocity (m/s, f64) as a rapier vector.
#[inline]
pub fn to_rapier(p: [f64; 2]) -> Vector {
    Vector::new(p[0] as f32, p[1] as f32)
}

/// A rapier vector back to `[x, y]`.
#[inline]
pub fn from_rapier(v: Vector) -> [f64; 2] {
    [v.x as f64, v.y as f64]
}

/// A world point (m) in rapier's frame, and back.
#[inline]
pub fn to_local(origin: [f64; 2], p: [f64; 2]) -> Vector {
    to_rapier([p[0] - origin[0], p[1] - origin[1]])
}
#[inline]
pub fn to_world(origin: [f64; 2], v: Vector) -> [f64; 2] {
    [v.x as f64 + origin[0], v.y as f64 + origin[1]]
}

/// A world point as rapier will hold it (rounded to `f32` in rapier's frame).
pub fn rounded(origin: [f64; 2], p: [f64; 2]) -> [f64; 2] {
    to_world(origin, to_local(origin, p))
}

impl UavWorld {
    /// Builds the world for `sc`'s UAVs (starts, initial velocities, body radius, mass) and the
    /// given obstacles (the scenario's own or a random field's).
    pub fn build(sc: &Scenario, obstacles: &[ObstacleSpec], set: &PhysicsSettings) -> Result<Self> {
        set.check()?;
        for (o, ob) in obstacles.iter().enumerate() {
            if !(ob.radius > 0.0
                && ob.radius.is_finite()
                && ob.center.iter().all(|c| c.is_finite()))
            {
                return Err(Error::Usage(format!(
                    "obstacle {}: centre and radius must be finite with radius > 0",
                    o + 1
                )));
            }
        }
        let origin = origin(sc, obstacles);
        let dt = sc.sim.dt;
        // Largest relative travel of two bodies in one step (m): two UAVs at full speed head-on.
        let vmax = sc.phys.vmax
            * if sc.sim.velocity_clamp == VelocityClamp::Axis {
                2f64.sqrt()
            } else {
                1.0
            };
        let travel = 2.0 * vmax * dt;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters = IntegrationParameters {
            dt: dt as f32,
            num_solver_iterations: set.solver_iterations,
            max_ccd_substeps: if set.ccd { 1 } else { 0 },
            // Speculative contacts out to 1.5 steps of the fastest closing speed, so that the
            // contact solver sees every touch that can happen within a step and lands the body
            // on the surface (CCD would leave its slop as penetration).
            normalized_prediction_distance: (1.5 * travel).max(0.02) as f32,
            // No unbiased "relax" pass: it runs after the positions moved and limits the
            // velocity for the *next* step, so with restitution rapier would bounce a UAV off
            // an obstacle it is still centimetres away from (and that the controller might
            // still steer clear of). Without it the solver acts only on contacts within the
            // step, as the fast simulator's distance judge does.
            num_internal_stabilization_iterations: 0,
            // CCD slop (m), left as penetration where CCD clamps a body at its time of impact:
            // rapier's default 5 mm is a tenth of the UAV body radius.
            normalized_allowed_linear_error: 0.001,
            // Recycled pairs keep manifold distances up to 5 cm stale; penetration depths are
            // read from the manifolds, so every pair is recomputed every step.
            contact_recycling: false,
            ..IntegrationParameters::default()
        };
        let events = ActiveEvents::COLLISION_EVENTS | ActiveEvents::CONTACT_FORCE_EVENTS;
        let material = |b: ColliderBuilder| {
            b.restitution(set.restitution as f32)
                .friction(set.friction as f32)
                .active_events(events)
                .contact_force_event_threshold(0.0)
        };
        let mut colliders = HashMap::new();
        let mut uavs = Vec::with_capacity(sc.n());
        let rho = sc.phys.body_radius as f32;
        for (i, u) in sc.uavs.iter().enumerate() {
            let rb = RigidBodyBuilder::dynamic()
                .translation(to_local(origin, u.start))
                .linvel(to_rapier(u.velocity))
                .linear_damping(0.0)
                .angular_damping(0.0)
                .lock_rotations()
                .can_sleep(false)
                .ccd_enabled(set.ccd);
            let co = material(ColliderBuilder::ball(rho).mass(sc.phys.mass as f32));
            let (h, c) = world.insert(rb, co);
            uavs.push(h);
            colliders.insert(c, Body::Uav(i));
        }
        let mut obs = Vec::with_capacity(obstacles.len());
        for (o, ob) in obstacles.iter().enumerate() {
            // A moving obstacle is a kinematic body: the stepper sets its next position, p(t)
            // of docs/model.md "Obstacle motion", and rapier derives its velocity for contacts.
            let rb = if ob.motion.is_still() {
                RigidBodyBuilder::fixed()
            } else {
                RigidBodyBuilder::kinematic_position_based()
            }
            .translation(to_local(origin, ob.center));
            let co = material(ColliderBuilder::ball(ob.radius as f32));
            let (h, c) = world.insert(rb, co);
            obs.push(h);
            colliders.insert(c, Body::Obstacle(o));
        }
        Ok(Self {
            world,
            origin,
            uavs,
            obstacles: obs,
            colliders,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_out_of_range_name_the_flag() {
        let ok = PhysicsSettings::default();
        assert!(ok.check().is_ok());
        for (bad, flag) in [
            (
                PhysicsSettings {
                    restitution: 1.5,
                    ..ok
                },
                "--restitution",
            ),
            (
                PhysicsSettings {
                    restitution: f64::NAN,
                    ..ok
                },
                "--restitution",
            ),
            (
                PhysicsSettings {
                    friction: -0.1,
                    ..ok
                },
                "--friction",
            ),
            (
                PhysicsSettings {
                    solver_iterations: 0,
                    ..ok
                },
                "--solver-iterations",
            ),
        ] {
            let e = bad.check().unwrap_err();
            assert!(e.to_string().contains(flag), "{e}");
            assert_eq!(e.exit_code(), 2);
        }
    }

    #[test]
    fn world_has_one_dynamic_ball_per_uav_and_a_fixed_ball_per_obstacle() {
        let sc = Scenario::default_paper();
        let w = UavWorld::build(&sc, &sc.obstacles, &PhysicsSettings::default()).unwrap();
        assert_eq!(w.origin, [10.0, 10.0]);
        assert_eq!(
            (w.uavs.len(), w.obstacles.len(), w.colliders.len()),
            (4, 2, 6)
        );
        let b = &w.world.bodies[w.uavs[3]];
        assert!(b.is_dynamic() && b.is_ccd_enabled());
        assert!((b.mass() - 50.0).abs() < 1e-3, "mass {}", b.mass());
        assert_eq!(to_world(w.origin, b.translation()), [-1.0, -1.0]);
        assert_eq!(from_rapier(b.linvel()), [1.0, 1.0]);
        let o = &w.world.bodies[w.obstacles[1]];
        assert!(o.is_fixed());
        assert_eq!(to_world(w.origin, o.translation()), [15.0, 12.0]);
        assert_eq!(w.world.gravity, Vector::ZERO);
    }

    #[test]
    fn bad_obstacle_is_rejected() {
        let sc = Scenario::default_paper();
        let obs = [ObstacleSpec::still([1.0, f64::INFINITY], 0.5)];
        let e = UavWorld::build(&sc, &obs, &PhysicsSettings::default())
            .err()
            .unwrap();
        assert!(e.to_string().contains("obstacle 1"), "{e}");
    }
}
