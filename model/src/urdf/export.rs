//! URDF export: an [`ArmModel`] as URDF text, its joint frames as the link frames.

use crate::model::ArmModel;
use std::fmt::Write as _;

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The URDF text of `model`: link `i`'s frame is D-H frame `i`, every joint axis is its
/// z, the tool is a fixed joint to a link `tool0`; armature goes in `<dynamics armature>`.
pub fn to_urdf_string(model: &ArmModel) -> String {
    let mut s = String::new();
    let v3 = |v: [f64; 3]| format!("{} {} {}", v[0], v[1], v[2]);
    let _ = writeln!(s, "<?xml version=\"1.0\"?>\n<!-- cosim arm model {}: modified D-H frames as link frames; SI units -->", xml_escape(&model.name));
    let _ = writeln!(
        s,
        "<robot name=\"{}\">\n  <link name=\"base_link\"/>",
        xml_escape(&model.name)
    );
    let mut parent = "base_link".to_string();
    for (i, j) in model.joints.iter().enumerate() {
        let child = format!("link{}", i + 1);
        let origin = j.placement.frame();
        let xyz = [origin.pos.x, origin.pos.y, origin.pos.z];
        let [ixx, iyy, izz, ixy, ixz, iyz] = j.link.inertia;
        let _ = write!(
            s,
            "  <joint name=\"{name}\" type=\"revolute\">\n    <origin xyz=\"{xyz}\" rpy=\"{rpy}\"/>\n    <parent link=\"{parent}\"/>\n    <child link=\"{child}\"/>\n    <axis xyz=\"0 0 1\"/>\n    <limit lower=\"{lo}\" upper=\"{hi}\" effort=\"{eff}\" velocity=\"{vel}\"/>\n    <dynamics damping=\"{damp}\" friction=\"0\" armature=\"{arm}\"/>\n  </joint>\n  <link name=\"{child}\">\n    <inertial>\n      <origin xyz=\"{com}\" rpy=\"0 0 0\"/>\n      <mass value=\"{mass}\"/>\n      <inertia ixx=\"{ixx}\" ixy=\"{ixy}\" ixz=\"{ixz}\" iyy=\"{iyy}\" iyz=\"{iyz}\" izz=\"{izz}\"/>\n    </inertial>\n  </link>\n",
            name = xml_escape(&j.name),
            xyz = v3(xyz),
            rpy = v3(origin.rpy()),
            lo = j.range[0],
            hi = j.range[1],
            eff = j.torque_limit,
            vel = j.speed_limit,
            damp = j.damping,
            arm = j.armature,
            com = v3(j.link.com),
            mass = j.link.mass,
        );
        parent = child;
    }
    let _ = write!(
        s,
        "  <joint name=\"tool\" type=\"fixed\">\n    <origin xyz=\"{}\" rpy=\"{}\"/>\n    <parent link=\"{parent}\"/>\n    <child link=\"tool0\"/>\n  </joint>\n  <link name=\"tool0\"/>\n</robot>\n",
        v3(model.tool),
        v3(model.tool_rpy)
    );
    s
}
