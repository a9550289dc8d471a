//! Cost of the frame path's primitives in one process (no cross-process
//! wake-up, which the graph run measures): publish (loan, write in place,
//! send, notify), the listener wait that finds the notification, and taking
//! the latest sample.

#![allow(missing_docs)] // criterion_group! generates an undocumented fn

use criterion::{criterion_group, criterion_main, Criterion};
use hexacue_common::wire::{LegCommand, ServoFeedback};
use hexacue_runtime::cleanup::remove_unused_domain;
use hexacue_runtime::graph::Graph;
use hexacue_runtime::ports::{FramePublisher, FrameSubscriber};

fn bench(c: &mut Criterion) {
    let prefix = format!("bench{}", std::process::id());
    {
        let g = Graph::join(&prefix, "bench").expect("node");
        let mut publ = FramePublisher::<LegCommand>::create(&g, 25_000_000).expect("publisher");
        let mut sub = FrameSubscriber::<LegCommand>::create(&g, 25_000_000).expect("subscriber");
        let mut seq = 0u64;
        c.bench_function("hop: publish + wait + take_latest (LegCommand)", |b| {
            b.iter(|| {
                seq += 1;
                publ.publish(seq, 1, LegCommand::default()).expect("send");
                sub.wait(Some(1_000_000)).expect("wait");
                sub.take_latest().expect("receive").expect("a frame")
            })
        });
        let mut fpub =
            FramePublisher::<ServoFeedback>::create_named(&g, "fb", 0, None).expect("publisher");
        c.bench_function("publish without notify (ServoFeedback, 240 B)", |b| {
            b.iter(|| {
                seq += 1;
                fpub.publish(seq, 1, ServoFeedback::default())
                    .expect("send")
            })
        });
    }
    let _ = remove_unused_domain(&prefix);
}

criterion_group!(benches, bench);
criterion_main!(benches);
