//! One tick of the real input process loop ([`InputNode::frame`]: absolute
//! sleep, scenario sample, publish, status) allocates nothing but
//! iceoryx2's one allocation per loaned sample.

use hexacue_common::config::Config;
use hexacue_input::node::{AtEnd, InputNode, NodeArgs};
use hexacue_runtime::process::ProcessArgs;
use hexacue_test_support::{assert_allocator_counts, count_allocations, unique_prefix, Domain};

#[test]
fn a_tick_of_the_process_loop_allocates_only_iceoryx2_loans() {
    assert_allocator_counts();
    let prefix = unique_prefix("inp");
    let _domain = Domain(prefix.clone());
    let args = NodeArgs {
        scenario: "builtin:figure6".into(),
        at_end: AtEnd::Loop,
        frames: 0,
        process: ProcessArgs {
            prefix: prefix.clone(),
            ..ProcessArgs::default()
        },
    };
    let mut node = InputNode::new(Config::default(), &args).expect("input node");
    for _ in 0..10 {
        node.frame().expect("tick");
    }
    let sent = node.samples_sent();
    let (allocations, ()) = count_allocations(|| {
        for _ in 0..100 {
            node.frame().expect("tick");
        }
    });
    let loans = node.samples_sent() - sent;
    assert!(loans >= 100, "{loans} loans");
    assert_eq!(
        allocations, loans,
        "allocations besides iceoryx2's one per loaned sample"
    );
}
