//! The byte-identical resume check of a slot's snapshot through JSON, shared by the
//! observations that carry episode state (`tests/map_observation.rs`,
//! `tests/guide_observation.rs`; included by `#[path]`).

use rand::SeedableRng;
use reppo_sim::{AutoReset, ObsMode, SimConfig, SimRng, Slot, SlotSnapshot};

/// A fixed, wandering action sequence.
pub fn action(k: usize) -> [f32; 2] {
    [0.4, ((k % 11) as f32 - 5.0) / 5.0]
}

/// Flies a slot of `cfg` 40 steps, snapshots it through JSON into a fresh slot, and
/// checks both fly the next 400 steps to the same bits (observations, rewards, final
/// observations). Returns the snapshot for the caller's own checks.
pub fn assert_slot_resumes_byte_identical(cfg: &SimConfig) -> SlotSnapshot {
    let d = cfg.spec(ObsMode::Relative).obs_dim();
    let mut a = Slot::new(cfg, SimRng::seed_from_u64(9));
    let (mut o, mut fo) = (vec![0.0; d], vec![0.0; d]);
    for k in 0..40 {
        a.step(
            &action(k),
            AutoReset::SameStep,
            ObsMode::Relative,
            &mut o,
            &mut fo,
        );
    }
    let snap = a.snapshot();
    let json = serde_json::to_string(&snap).unwrap();
    let back: SlotSnapshot = serde_json::from_str(&json).unwrap();
    assert_eq!(back, snap);
    let mut b = Slot::new(cfg, SimRng::seed_from_u64(1));
    b.check_snapshot(&back).unwrap();
    b.restore(&back);
    assert_eq!(b.env().map(), a.env().map());
    assert_eq!(b.env().guide(), a.env().guide());
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut ob = vec![0.0; d];
    b.env().observe(ObsMode::Relative, &mut ob);
    a.env().observe(ObsMode::Relative, &mut o);
    assert_eq!(bits(&o), bits(&ob), "the restored observation");
    let mut fb = vec![0.0; d];
    for k in 0..400 {
        let act = action(k + 3);
        let sa = a.step(
            &act,
            AutoReset::SameStep,
            ObsMode::Relative,
            &mut o,
            &mut fo,
        );
        let sb = b.step(
            &act,
            AutoReset::SameStep,
            ObsMode::Relative,
            &mut ob,
            &mut fb,
        );
        assert_eq!(sa.reward.to_bits(), sb.reward.to_bits());
        assert_eq!(bits(&o), bits(&ob), "step {k}");
        // The final observation is written only when an episode ends.
        if sa.ended() {
            assert_eq!(bits(&fo), bits(&fb), "step {k}");
        }
    }
    snap
}
