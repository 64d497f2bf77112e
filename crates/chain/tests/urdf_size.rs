//! Long URDF chains load in time linear in their joints: the tree checks walk each link once.

use kinedec_chain::SerialChain;

/// A URDF of `n` revolute joints in one chain, `l0` to `l{n}`.
fn long_chain(n: usize) -> String {
    let mut text = String::from("<?xml version=\"1.0\"?>\n<robot name=\"long\">\n");
    for k in 0..=n {
        text += &format!("  <link name=\"l{k}\"/>\n");
    }
    for k in 0..n {
        text += &format!(
            "  <joint name=\"j{k}\" type=\"revolute\">\n    <parent link=\"l{k}\"/>\n    \
             <child link=\"l{}\"/>\n    <origin xyz=\"0 0 0.001\" rpy=\"0 0 0\"/>\n    \
             <axis xyz=\"0 0 1\"/>\n    <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>\n  \
             </joint>\n",
            k + 1
        );
    }
    text + "</robot>\n"
}

#[test]
fn a_chain_of_ten_thousand_joints_loads() {
    // A walk to the root per link made the cycle check quadratic (100 000 joints did not load
    // within a minute); the XML parse is the rest, linear (docs/ROBUSTNESS.md).
    let chain = SerialChain::from_urdf_str(&long_chain(10_000), None, None).unwrap();
    assert_eq!(chain.dof(), 10_000);
    let tip = chain.fk(&vec![0.0; 10_000]).unwrap();
    assert!((tip.translation().z - 10.0).abs() < 1e-9);
}
