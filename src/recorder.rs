//! An opt-in recorder of the load on every wall each step ([`World::record_loads`]); bodies
//! record their own series ([`crate::Body::record`]). Off by default: a scene without it pays
//! one branch per step.

use crate::World;
use dem_contact::ContactLaw;
use dem_core::Dim;
use serde::{Deserialize, Serialize};

/// The load on one wall after one step.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct LoadSample<D: Dim> {
    /// Time at the end of the step, s.
    pub time: f64,
    /// Force of the particles on the wall, N.
    pub force: D::Vector,
    /// Torque of the particles on the wall, N m (plain walls: about `torque_origin`; mesh
    /// walls: about their reference point).
    pub torque: D::AngVector,
    /// Touching particles.
    pub contacts: usize,
}

/// Per-step loads of every wall, one series per wall in index order (a wall added later starts
/// its series later; the samples carry their time).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct LoadSeries<D: Dim> {
    /// `walls[i]`: the series of `World::walls[i]`.
    pub walls: Vec<Vec<LoadSample<D>>>,
    /// `meshes[i]`: the series of mesh wall `i`.
    pub meshes: Vec<Vec<LoadSample<D>>>,
}

impl<D: Dim, L: ContactLaw<D>> World<D, L> {
    /// Starts (`true`, with empty series) or stops and drops (`false`) recording the force,
    /// torque and contact count of every plain and mesh wall after every step.
    pub fn record_loads(&mut self, on: bool) {
        self.load_series = on.then(Default::default);
    }

    /// The recorded wall loads, if recording is on.
    pub fn load_series(&self) -> Option<&LoadSeries<D>> {
        self.load_series.as_deref()
    }

    /// Takes the recorded series out, leaving empty ones (recording stays on).
    pub fn take_load_series(&mut self) -> Option<LoadSeries<D>> {
        self.load_series.as_mut().map(|s| std::mem::take(&mut **s))
    }

    pub(crate) fn record_step_loads(&mut self) {
        let time = self.time();
        let Some(s) = self.load_series.as_mut() else {
            return;
        };
        s.walls.resize(self.walls.len(), Vec::new());
        for (series, w) in s.walls.iter_mut().zip(&self.walls) {
            series.push(LoadSample {
                time,
                force: w.force,
                torque: w.torque,
                contacts: w.contacts,
            });
        }
        let meshes = self.machines.as_ref().map_or(&[][..], |m| &m.meshes[..]);
        s.meshes.resize(meshes.len(), Vec::new());
        for (series, w) in s.meshes.iter_mut().zip(meshes) {
            series.push(LoadSample {
                time,
                force: w.force,
                torque: w.torque,
                contacts: w.contacts,
            });
        }
    }
}
