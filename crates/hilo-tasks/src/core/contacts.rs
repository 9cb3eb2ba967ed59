//! Contact classes: every collision geometry of a robot is a foot, a limb of some leg (knee,
//! thigh, calf) or the trunk, so a task can reward feet, penalise limbs and end an episode on
//! trunk contact without looking at geometry names.

use hilo_model::{CollisionKind, Model};
use hilo_sim::Contact;

/// What a collision geometry belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactClass {
    /// The foot of leg `l` (model leg order).
    Foot(usize),
    /// Any other geometry on leg `l` (knee, thigh, calf).
    Limb(usize),
    /// The trunk (base body), or anything not on a leg.
    Trunk,
}

/// The class of each of `model`'s collisions (model order).
pub fn classify(model: &Model) -> Vec<ContactClass> {
    let mut body_leg = vec![None; model.bodies.len()];
    for (l, leg) in model.legs.iter().enumerate() {
        for &j in &leg.joints {
            // joint j moves body j + 1 (tree order; hilo-model convention)
            if let Some(b) = body_leg.get_mut(j + 1) {
                *b = Some(l);
            }
        }
    }
    model
        .collisions
        .iter()
        .map(|c| match (c.kind, body_leg.get(c.body).copied().flatten()) {
            (CollisionKind::Foot, Some(l)) => ContactClass::Foot(l),
            (CollisionKind::Trunk, _) => ContactClass::Trunk,
            (_, Some(l)) => ContactClass::Limb(l),
            (_, None) => ContactClass::Trunk,
        })
        .collect()
}

/// Legs tracked in a [`ContactSummary`] (quadrupeds and the loco-manipulator have 4).
pub const MAX_LEGS: usize = 4;

/// Contacts seen during one policy step (any physics sub-step).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ContactSummary {
    /// Foot flag of the simulator's force threshold, per leg, in any sub-step.
    pub feet: [bool; MAX_LEGS],
    /// Foot flag in the last sub-step.
    pub feet_now: [bool; MAX_LEGS],
    /// A limb (knee, thigh, calf) of the leg carried load or penetrated.
    pub limbs: [bool; MAX_LEGS],
    /// The trunk carried load or penetrated.
    pub trunk: bool,
}

impl ContactSummary {
    /// Adds one physics step's contacts.
    pub fn record(&mut self, classes: &[ContactClass], contacts: &[Contact], foot_flags: &[bool]) {
        for c in contacts {
            // speculative contacts carry no impulse and are still apart
            if c.impulse.x <= 0.0 && c.distance > 0.0 {
                continue;
            }
            match classes.get(c.collision) {
                Some(ContactClass::Limb(l)) if *l < MAX_LEGS => self.limbs[*l] = true,
                Some(ContactClass::Trunk) => self.trunk = true,
                _ => {}
            }
        }
        for (l, f) in foot_flags.iter().take(MAX_LEGS).enumerate() {
            self.feet[l] |= *f;
            self.feet_now[l] = *f;
        }
    }

    /// Adds a later step's summary: flags accumulate, `feet_now` becomes the later step's.
    pub fn merge(&mut self, later: &ContactSummary) {
        for l in 0..MAX_LEGS {
            self.feet[l] |= later.feet[l];
            self.limbs[l] |= later.limbs[l];
        }
        self.feet_now = later.feet_now;
        self.trunk |= later.trunk;
    }

    /// Any limb or trunk contact.
    pub fn any_body(&self) -> bool {
        self.trunk || self.limbs.iter().any(|x| *x)
    }
}
