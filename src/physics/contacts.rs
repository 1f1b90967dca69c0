//! The contact record of a co-simulation: rapier's collision and contact-force events, collected
//! per step and folded into one [`Contact`] per touching interval of a body pair.
//!
//! rapier pairs two bodies ("collision started") as soon as the narrow phase gives them solver
//! contacts, i.e. within its speculative margin of each other; that alone is not a touch. With
//! the world of [`crate::physics::world`] (no unbiased relax pass) the solver pushes on a pair
//! (contact force > 0) only when the pair would otherwise close the gap within the current step,
//! and then stops it on the surface, up to the linearisation of the contact normal over one step
//! (a fraction of a millimetre when passing at an angle). An interval therefore counts as a
//! [`Contact`] when the solver pushed or the manifolds put the surfaces within
//! [`TOUCH_TOLERANCE_M`] of each other; otherwise it is a [`NearMiss`].

use rapier2d::prelude::{
    ColliderHandle, ColliderSet, CollisionEvent, ContactPair, EventHandler, NarrowPhase,
    RigidBodySet, SoftBodySet, SoftBodyTearEvent,
};
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};
use std::sync::Mutex;

/// Surfaces this close (m) count as touching even without a solver push: 0.1 mm, a hundred
/// times the f32 rounding of rapier's positions at these coordinates.
pub const TOUCH_TOLERANCE_M: f64 = 1e-4;

/// A body of the co-simulation (0-based indices; output writes them 1-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Body {
    Uav(usize),
    Obstacle(usize),
}

impl Body {
    /// `UAV2`, `obstacle 1` (1-based).
    pub fn label(self) -> String {
        match self {
            Body::Uav(i) => format!("UAV{}", i + 1),
            Body::Obstacle(o) => format!("obstacle {}", o + 1),
        }
    }
    /// 1-based index.
    pub fn number(self) -> usize {
        match self {
            Body::Uav(i) | Body::Obstacle(i) => i + 1,
        }
    }
}

/// What touched what.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ContactKind {
    #[serde(rename = "uav-obstacle")]
    UavObstacle,
    #[serde(rename = "uav-uav")]
    UavUav,
}

impl ContactKind {
    pub fn name(self) -> &'static str {
        match self {
            ContactKind::UavObstacle => "uav-obstacle",
            ContactKind::UavUav => "uav-uav",
        }
    }
}

/// One touching interval of a body pair.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Time of the first state at which the surfaces touched (s): the end of the step in which
    /// the solver first pushed, or the state at which the manifolds first showed the touch.
    pub t: f64,
    /// Time the pair separated (s), or the end of the run.
    pub t_end: f64,
    pub kind: ContactKind,
    /// The UAV (for uav-uav the lower-numbered one).
    pub a: Body,
    /// The obstacle or the other UAV.
    pub b: Body,
    /// Largest total contact force over the interval (N): rapier's summed contact impulse / dt.
    pub max_force: f64,
    /// Largest impulse of one step (N s).
    pub max_impulse: f64,
    /// Deepest penetration seen in the contact manifolds (m); 0 when the bodies only touched.
    pub max_penetration: f64,
}

impl Contact {
    pub fn duration(&self) -> f64 {
        self.t_end - self.t
    }

    /// One readable line.
    pub fn line(&self) -> String {
        let what = match self.kind {
            ContactKind::UavObstacle => format!("{} hit {}", self.a.label(), self.b.label()),
            ContactKind::UavUav => format!("{} and {} touched", self.a.label(), self.b.label()),
        };
        format!(
            "{what} at t = {:.2} s for {:.2} s: max force {:.1} N (impulse {:.2} N s), deepest penetration {:.3} mm",
            self.t,
            self.duration(),
            self.max_force,
            self.max_impulse,
            self.max_penetration * 1e3
        )
    }
}

/// A speculative-only interval: rapier's narrow phase paired the bodies but they never touched.
#[derive(Debug, Clone, PartialEq)]
pub struct NearMiss {
    /// Time the pair entered rapier's speculative margin (s).
    pub t: f64,
    pub kind: ContactKind,
    pub a: Body,
    pub b: Body,
    /// Smallest surface gap the manifolds reported (m).
    pub min_gap: f64,
}

impl NearMiss {
    pub fn line(&self) -> String {
        format!(
            "near miss: {} and {} came within {:.4} m at t = {:.2} s",
            self.a.label(),
            self.b.label(),
            self.min_gap.max(0.0),
            self.t
        )
    }
}

/// Collects rapier's events during one `step` (rapier calls the handler through `&self`).
#[derive(Default)]
pub struct EventCollector {
    collisions: Mutex<Vec<CollisionEvent>>,
    /// (collider1, collider2, total force magnitude N).
    forces: Mutex<Vec<(ColliderHandle, ColliderHandle, f32)>>,
}

impl EventHandler for EventCollector {
    fn handle_collision_event(
        &self,
        _: &RigidBodySet,
        _: &ColliderSet,
        event: CollisionEvent,
        _: Option<&ContactPair>,
    ) {
        self.collisions.lock().expect("event lock").push(event);
    }

    fn handle_contact_force_event(
        &self,
        _dt: f32,
        _: &RigidBodySet,
        _: &ColliderSet,
        pair: &ContactPair,
        total_force_magnitude: f32,
    ) {
        self.forces.lock().expect("event lock").push((
            pair.collider1,
            pair.collider2,
            total_force_magnitude,
        ));
    }

    fn handle_soft_body_tear_event(&self, _: &SoftBodySet, _: &SoftBodyTearEvent) {}
}

#[derive(Debug, Clone)]
struct Open {
    colliders: (ColliderHandle, ColliderHandle),
    since: f64,
    touched: Option<f64>,
    max_force: f64,
    max_penetration: f64,
    min_gap: f64,
}

/// Folds the per-step events into [`Contact`]s and [`NearMiss`]es.
#[derive(Debug, Default)]
pub struct ContactTracker {
    /// Which body each collider belongs to.
    bodies: HashMap<ColliderHandle, Body>,
    open: BTreeMap<(Body, Body), Open>,
    pub contacts: Vec<Contact>,
    pub near_misses: Vec<NearMiss>,
}

fn kind_and_order(a: Body, b: Body) -> Option<(ContactKind, Body, Body)> {
    match (a, b) {
        (Body::Uav(i), Body::Uav(j)) => Some((
            ContactKind::UavUav,
            Body::Uav(i.min(j)),
            Body::Uav(i.max(j)),
        )),
        (Body::Uav(_), Body::Obstacle(_)) => Some((ContactKind::UavObstacle, a, b)),
        (Body::Obstacle(_), Body::Uav(_)) => Some((ContactKind::UavObstacle, b, a)),
        (Body::Obstacle(_), Body::Obstacle(_)) => None,
    }
}

impl ContactTracker {
    pub fn new(bodies: HashMap<ColliderHandle, Body>) -> Self {
        Self {
            bodies,
            ..Default::default()
        }
    }

    fn key(&self, c1: ColliderHandle, c2: ColliderHandle) -> Option<(Body, Body)> {
        let a = *self.bodies.get(&c1)?;
        let b = *self.bodies.get(&c2)?;
        let (_, a, b) = kind_and_order(a, b)?;
        Some((a, b))
    }

    /// Takes the events of the step from state `t0` (s) to `t0 + dt` and reads the manifolds of
    /// every open pair (computed by rapier on the state at `t0`, before the step moved the
    /// bodies).
    pub fn after_step(&mut self, events: &EventCollector, narrow: &NarrowPhase, t0: f64, dt: f64) {
        let t1 = t0 + dt;
        let collisions = std::mem::take(&mut *events.collisions.lock().expect("event lock"));
        let forces = std::mem::take(&mut *events.forces.lock().expect("event lock"));
        let mut stopped = Vec::new();
        for ev in collisions {
            match ev {
                CollisionEvent::Started(c1, c2, _) => {
                    if let Some(key) = self.key(c1, c2) {
                        self.open.entry(key).or_insert(Open {
                            colliders: (c1, c2),
                            since: t0,
                            touched: None,
                            max_force: 0.0,
                            max_penetration: 0.0,
                            min_gap: f64::INFINITY,
                        });
                    }
                }
                CollisionEvent::Stopped(c1, c2, _) => {
                    if let Some(key) = self.key(c1, c2) {
                        stopped.push(key);
                    }
                }
            }
        }
        for (c1, c2, f) in forces {
            if let Some(key) = self.key(c1, c2) {
                if let Some(o) = self.open.get_mut(&key) {
                    if f > 0.0 {
                        // The push stops the pair on the surface at the end of this step.
                        o.touched = Some(o.touched.map_or(t1, |t| t.min(t1)));
                        o.max_force = o.max_force.max(f as f64);
                    }
                }
            }
        }
        for o in self.open.values_mut() {
            if let Some(pair) = narrow.contact_pair(o.colliders.0, o.colliders.1) {
                for m in pair.manifolds() {
                    for p in &m.points {
                        let d = p.dist as f64;
                        o.min_gap = o.min_gap.min(d);
                        if d <= TOUCH_TOLERANCE_M {
                            o.touched = Some(o.touched.map_or(t0, |t| t.min(t0)));
                            o.max_penetration = o.max_penetration.max(-d);
                        }
                    }
                }
            }
        }
        for key in stopped {
            self.close(key, t0, dt);
        }
    }

    fn close(&mut self, key: (Body, Body), t_end: f64, dt: f64) {
        let Some(o) = self.open.remove(&key) else {
            return;
        };
        let (kind, a, b) =
            kind_and_order(key.0, key.1).expect("pair keys are UAV pairs or UAV-obstacle");
        match o.touched {
            Some(t) => self.contacts.push(Contact {
                t,
                t_end: t_end.max(t),
                kind,
                a,
                b,
                max_force: o.max_force,
                max_impulse: o.max_force * dt,
                max_penetration: o.max_penetration,
            }),
            None => self.near_misses.push(NearMiss {
                t: o.since,
                kind,
                a,
                b,
                min_gap: o.min_gap,
            }),
        }
    }

    /// Closes every open interval at the end of the run (s) and sorts the record by time.
    pub fn finish(&mut self, t_end: f64, dt: f64) {
        let keys: Vec<_> = self.open.keys().copied().collect();
        for k in keys {
            self.close(k, t_end, dt);
        }
        let by_time = |x: f64, y: f64| x.total_cmp(&y);
        self.contacts
            .sort_by(|x, y| by_time(x.t, y.t).then(x.a.cmp(&y.a)).then(x.b.cmp(&y.b)));
        self.near_misses
            .sort_by(|x, y| by_time(x.t, y.t).then(x.a.cmp(&y.a)).then(x.b.cmp(&y.b)));
    }
}
