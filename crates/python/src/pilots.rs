//! The hand-written pilots (`reppo.policies`): the shortest-path oracle, the reactive
//! rule and the frontier explorer, acting on one `reppo.UavEnv`.

use crate::Env;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A hand-written pilot by name (`reppo_pilots::PILOTS`).
#[pyclass(module = "reppo._reppo", unsendable)]
pub struct Pilot {
    pilot: Box<dyn reppo_ppo::Pilot>,
    name: String,
    /// The episode the pilot prepared for (seed and step count at its start).
    episode: Option<u64>,
}

#[pymethods]
impl Pilot {
    /// `Pilot(name)`.
    #[new]
    fn new(name: &str) -> PyResult<Self> {
        let pilot = reppo_pilots::pilot_by_name(name).ok_or_else(|| {
            PyValueError::new_err(format!(
                "unknown pilot `{name}`: expected one of {}",
                reppo_pilots::PILOTS.join(", ")
            ))
        })?;
        Ok(Self {
            pilot,
            name: name.into(),
            episode: None,
        })
    }

    /// The action for the env's current state, its `action_dim` numbers (`(a0, a1)` in the
    /// plane, with the climb at free altitude; the pilot plans again when a new episode
    /// has started).
    fn act(&mut self, env: PyRef<'_, Env>) -> PyResult<Vec<f32>> {
        let world = env.core.env();
        self.pilot
            .check_world(world.config())
            .map_err(PyValueError::new_err)?;
        if world.steps() == 0 || self.episode != Some(world.episode_seed()) {
            self.pilot.begin(&[world]);
            self.episode = Some(world.episode_seed());
        }
        let spec = world.spec(self.pilot.obs_mode());
        let mut obs = vec![0.0f32; spec.obs_dim()];
        world.observe(spec.obs_mode, &mut obs);
        let mut a = vec![0.0f32; spec.action_dim];
        self.pilot.act(&[0], &[world], &obs, &mut a);
        Ok(a)
    }

    /// The pilot's name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }
}
