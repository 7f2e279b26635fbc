//! Has the projectile gone through? Which nodes still hang on the supports?

use crate::network::Network;

/// Marks the nodes connected to a support (a fixed node) through intact
/// links; with no fixed node, the largest connected piece of the sheet.
pub(crate) fn supported_nodes(network: &Network, out: &mut Vec<bool>) {
    let n = network.nodes.len();
    let roots = network.pieces();
    let mut anchored = vec![false; n];
    let fixed = &network.nodes.fixed;
    if fixed.iter().any(|&f| f) {
        for i in 0..n {
            if fixed[i] {
                anchored[roots[i] as usize] = true;
            }
        }
    } else {
        let mut size = vec![0u32; n];
        for &r in &roots {
            size[r as usize] += 1;
        }
        let biggest = (0..n).max_by_key(|&r| size[r]).unwrap_or(0);
        anchored[biggest] = true;
    }
    out.clear();
    out.extend(roots.iter().map(|&r| anchored[r as usize]));
}
