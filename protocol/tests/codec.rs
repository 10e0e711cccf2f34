//! Contract: every message survives a round trip; no bytes make decode panic.

use cambrain_protocol::{decode, encode, Batch, DecodeError, Genome, Message, Ready, Results, Round};
use proptest::prelude::*;

fn genome() -> impl Strategy<Value = Genome> {
    (
        any::<u32>(),
        any::<u64>(),
        proptest::collection::vec(any::<u8>(), 0..600),
    )
        .prop_map(|(index, seed, segments)| Genome { index, seed, segments })
}

fn message() -> impl Strategy<Value = Message> {
    prop_oneof![
        ("[a-z0-9-]{1,12}", any::<u32>(), "[a-z0-9/.-]{0,20}").prop_map(
            |(worker, capacity, evaluator)| Message::Ready(Ready {
                worker,
                capacity,
                evaluator
            })
        ),
        (
            "[a-z0-9-]{1,12}",
            any::<u64>(),
            any::<u32>(),
            any::<u32>(),
            any::<[u8; 32]>(),
            proptest::collection::vec(genome(), 0..8)
        )
            .prop_map(|(run, batch, stage, generation, task, genomes)| Message::Batch(Batch {
                run,
                batch,
                round: Round { stage, generation },
                evaluator: "cambrain-eval/1".into(),
                task,
                genomes
            })),
        (
            "[a-z0-9-]{1,12}",
            any::<u64>(),
            any::<u32>(),
            proptest::collection::vec((any::<u32>(), -1e9f64..1e9), 0..50),
            proptest::collection::vec(-1e9f64..1e9, 0..100)
        )
            .prop_map(|(run, batch, generation, fitness, trials)| Message::Results(Results {
                run,
                batch,
                round: Round { stage: 1, generation },
                worker: "w".into(),
                fitness,
                trials
            })),
    ]
}

proptest! {
    #[test]
    fn round_trip(m in message()) {
        prop_assert_eq!(decode(&encode(&m)), Ok(m));
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = decode(&bytes);
    }

    #[test]
    fn truncated_or_flipped_messages_never_panic(m in message(), cut in any::<prop::sample::Index>(), flip in any::<prop::sample::Index>()) {
        let bytes = encode(&m);
        let cut = cut.index(bytes.len());
        prop_assert!(decode(&bytes[..cut]).is_err());
        let mut flipped = bytes.clone();
        let i = flip.index(flipped.len());
        flipped[i] ^= 0x5a;
        let _ = decode(&flipped);
    }
}

#[test]
fn a_huge_length_prefix_is_refused_without_allocating_it() {
    // Version 1, variant 0 (Ready), then a worker name claiming 2^41 bytes.
    let mut b = encode(&Message::Ready(Ready {
        worker: String::new(),
        capacity: 0,
        evaluator: String::new(),
    }));
    b.truncate(2);
    b.extend([0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x20]);
    assert!(matches!(decode(&b), Err(DecodeError::Malformed { .. })));
}
