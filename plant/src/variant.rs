//! A lane's plant variant between its two forms: the model's
//! ([`cosim_model::variant::Variant`], what studies draw and result files hold) and the
//! wire's ([`LaneVariant`], what an episode carries per lane).

use cosim_bus::{LaneVariant, MAX_DOF};
use cosim_model::variant::Variant;

/// The wire form of `variant`, number `index` of its study's table. Scales past
/// [`MAX_DOF`] joints are dropped (no arm has them).
pub fn to_wire(variant: &Variant, index: u32) -> LaneVariant {
    let mut w = LaneVariant::nominal();
    w.payload_mass = variant.payload_mass;
    w.payload_com = variant.payload_com;
    w.noise_q = variant.noise_q;
    w.noise_qd = variant.noise_qd;
    w.noise_seed = variant.noise_seed;
    w.delay = variant.delay;
    w.index = index;
    for (to, from) in [
        (&mut w.mass_scale, &variant.mass_scale),
        (&mut w.damping_scale, &variant.damping_scale),
        (&mut w.armature_scale, &variant.armature_scale),
        (&mut w.torque_scale, &variant.torque_scale),
    ] {
        let n = from.len().min(MAX_DOF);
        to[..n].copy_from_slice(&from[..n]);
    }
    w
}

/// The arm of each of `variants` (`model` with it applied): the arms a plant's lanes
/// simulate. Refused with [`BadSpec`](cosim_bus::PlantStatus::BadSpec) if a variant is
/// out of range ([`LaneVariant::check`]) or its arm is not a valid model.
pub fn lane_arms(
    model: &cosim_model::model::ArmModel,
    variants: &[LaneVariant],
) -> Result<Vec<cosim_model::model::ArmModel>, cosim_bus::PlantStatus> {
    let dof = model.dof();
    variants
        .iter()
        .map(|v| {
            v.check(dof).map_err(|_| cosim_bus::PlantStatus::BadSpec)?;
            let arm = from_wire(v, dof).apply(model);
            arm.validate()
                .map_err(|_| cosim_bus::PlantStatus::BadSpec)?;
            Ok(arm)
        })
        .collect()
}

/// The model form of the wire's `lane` for an arm of `dof` joints (at most [`MAX_DOF`]).
pub fn from_wire(lane: &LaneVariant, dof: usize) -> Variant {
    let dof = dof.min(MAX_DOF);
    Variant {
        payload_mass: lane.payload_mass,
        payload_com: lane.payload_com,
        mass_scale: lane.mass_scale[..dof].to_vec(),
        damping_scale: lane.damping_scale[..dof].to_vec(),
        armature_scale: lane.armature_scale[..dof].to_vec(),
        torque_scale: lane.torque_scale[..dof].to_vec(),
        noise_q: lane.noise_q,
        noise_qd: lane.noise_qd,
        delay: lane.delay,
        noise_seed: lane.noise_seed,
    }
}

/// Whether the arms of the variants `a` and `b` of an arm of `dof` joints are the same
/// bit for bit (payload, and the scales of the first `dof` joints; their sensors' parts do
/// not count): what lets a plant keep the lanes' arms it built when the next episode's
/// are the same.
pub fn same_arms(a: &[LaneVariant], b: &[LaneVariant], dof: usize) -> bool {
    fn bits(v: &LaneVariant, dof: usize) -> impl Iterator<Item = u64> + '_ {
        let dof = dof.min(cosim_bus::MAX_DOF);
        let scales = [
            &v.mass_scale,
            &v.damping_scale,
            &v.armature_scale,
            &v.torque_scale,
        ];
        [v.payload_mass]
            .into_iter()
            .chain(v.payload_com)
            .chain(
                scales
                    .into_iter()
                    .flat_map(move |s| s[..dof].iter().copied()),
            )
            .map(f64::to_bits)
    }
    a.len() == b.len() && a.iter().zip(b).all(|(a, b)| bits(a, dof).eq(bits(b, dof)))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use cosim_model::variant::{Robust, Spread};

    #[test]
    fn variants_cross_the_wire_unchanged() {
        let robust = Robust {
            variants: 3,
            payload_mass: Some(Spread::Range([0.0, 2.0])),
            link_mass_scale: Some(Spread::Range([0.8, 1.2])),
            noise_qd: Some(Spread::Range([0.0, 0.01])),
            delay: Some(Spread::Range([0.0, 2.0])),
            ..Robust::default()
        };
        for (i, v) in robust.draw(7, 6).iter().enumerate() {
            let w = to_wire(v, i as u32);
            w.check(6).unwrap();
            assert_eq!(w.index, i as u32);
            assert_eq!(&from_wire(&w, 6), v);
        }
        assert_eq!(from_wire(&LaneVariant::nominal(), 6), Variant::nominal(6));
    }
}
