//! Wire types of the cambrain service.
//!
//! Everything a coordinator and its workers send each other is a [`Message`]
//! inside an envelope: the protocol version (a postcard varint, read first),
//! then the message. [`decode`] checks the version before it reads anything
//! else, so a peer of another version gets [`DecodeError::WrongVersion`], not
//! a confusing parse error. What people and other programs read (progress,
//! status, artifacts) is JSON ([`report`]). Key expressions are built by
//! [`keys`], nowhere else.
//!
//! # The one design decision
//! This crate knows no zenoh and no tokio: it is bytes in, typed values out,
//! so every rule about the wire is tested without a network. Decoding never
//! panics, whatever the bytes.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use thiserror::Error;

pub mod keys;
pub mod report;

/// The protocol version; a peer with another version is refused. Version 2
/// added the trial scores to [`Results`].
pub const PROTOCOL_VERSION: u16 = 2;

/// The largest encoded message accepted (bytes).
pub const MAX_MESSAGE_BYTES: usize = 16 << 20;

/// A content hash (SHA-256).
pub type Hash = [u8; 32];

/// The SHA-256 of `bytes`.
pub fn hash(bytes: &[u8]) -> Hash {
    Sha256::digest(bytes).into()
}

/// A hash as lower-case hex, as it appears in keys and file names.
pub fn hex(h: &Hash) -> String {
    hex_bytes(h)
}

/// Lower-case hex of any bytes. Checkpoints hex whole populations every
/// generation, inside the coordinator's decision, so the digits go into a
/// byte buffer two at a time (`String::push` checks capacity and encodes
/// UTF-8 at every character: about 25 instructions a byte, here about 8).
pub fn hex_bytes(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut out = vec![0u8; bytes.len() * 2];
    for (pair, &b) in out.chunks_exact_mut(2).zip(bytes) {
        pair[0] = DIGITS[(b >> 4) as usize];
        pair[1] = DIGITS[(b & 15) as usize];
    }
    String::from_utf8(out).expect("hex digits are ASCII")
}

/// Set in [`Round::generation`] for a validation round: the best candidates
/// of generation `g` re-evaluated on validation arenas are round
/// `g | VALIDATION_ROUND`; it comes after generation `g` and before `g + 1`.
pub const VALIDATION_ROUND: u32 = 1 << 31;

/// One round of a run: a generation (or a validation round) of one stage of
/// one module. The one generation id on the wire, in the coordinator and in
/// its random streams. Rounds order as the run makes them: by module, then
/// stage, then generation, a validation round right after its generation.
///
/// On the wire it is the two `u32`s `stage`, `generation` (postcard writes a
/// struct as its fields), as before it had a type.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Round {
    /// `module << 16 | stage`.
    pub stage: u32,
    /// The generation within the stage, `| VALIDATION_ROUND` in a validation
    /// round.
    pub generation: u32,
}

impl Round {
    /// Generation `generation` of stage `stage` of module `module`.
    pub fn of(module: usize, stage: usize, generation: u32) -> Self {
        Self {
            stage: (module as u32) << 16 | stage as u32,
            generation,
        }
    }

    /// The module index.
    pub fn module(self) -> usize {
        (self.stage >> 16) as usize
    }

    /// Whether this is a validation round.
    pub fn is_validation(self) -> bool {
        self.generation & VALIDATION_ROUND != 0
    }

    /// The round's place in the run: later rounds give larger values.
    pub fn order(self) -> u64 {
        let g = (self.generation & !VALIDATION_ROUND) as u64;
        (self.stage as u64) << 33 | g << 1 | (self.generation >> 31) as u64
    }
}

impl PartialOrd for Round {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Round {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.order().cmp(&other.order())
    }
}

/// Worker -> coordinator: "my batch subscriber is declared; send me work".
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Ready {
    /// The worker's id (its key segment).
    pub worker: String,
    /// Batches it can hold at once.
    pub capacity: u32,
    /// Its evaluator version (`cambrain_eval::EVALUATOR_VERSION`).
    pub evaluator: String,
}

/// One genome to evaluate.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Genome {
    /// Its index in the generation.
    pub index: u32,
    /// Its evaluation seed.
    pub seed: u64,
    /// Its chromosome segments, one byte per cell.
    #[serde(with = "as_bytes")]
    pub segments: Vec<u8>,
}

/// A `Vec<u8>` through serde's bytes: postcard writes the same bytes as
/// for a sequence of `u8` (a varint length, then the bytes), but reads them
/// as one slice, not element by element (a worker decodes every genome of
/// every batch; with tiny evaluations that showed in profiles). JSON still
/// sees an array of numbers.
mod as_bytes {
    use serde::{de, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &[u8], s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(v)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<u8>, D::Error> {
        d.deserialize_byte_buf(Bytes)
    }

    struct Bytes;

    impl<'de> de::Visitor<'de> for Bytes {
        type Value = Vec<u8>;

        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("bytes")
        }

        fn visit_bytes<E: de::Error>(self, v: &[u8]) -> Result<Vec<u8>, E> {
            Ok(v.to_vec())
        }

        fn visit_byte_buf<E: de::Error>(self, v: Vec<u8>) -> Result<Vec<u8>, E> {
            Ok(v)
        }

        fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<u8>, A::Error> {
            // The hint comes from the input: capped, so a forged length
            // cannot allocate much before the elements run out.
            let mut v = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 12));
            while let Some(b) = seq.next_element()? {
                v.push(b);
            }
            Ok(v)
        }
    }
}

/// Coordinator -> worker: genomes to evaluate on a task.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Batch {
    /// The run.
    pub run: String,
    /// The batch id, unique within the run.
    pub batch: u64,
    /// The round the genomes belong to.
    pub round: Round,
    /// The evaluator version the run uses.
    pub evaluator: String,
    /// Content hash of the task (fetched once and cached by the worker).
    pub task: Hash,
    /// The genomes.
    pub genomes: Vec<Genome>,
}

/// Worker -> coordinator: the fitness of every genome of a batch.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// The run.
    pub run: String,
    /// The batch answered.
    pub batch: u64,
    /// The round of the batch.
    pub round: Round,
    /// The worker that evaluated it.
    pub worker: String,
    /// `(genome index, fitness)`, in batch order.
    pub fitness: Vec<(u32, f64)>,
    /// Every genome's trial scores, genome after genome in batch order:
    /// the task's `trials` values each, their mean the genome's fitness
    /// (`cambrain_eval::mean_of_trials`, to the bit). Lexicase selection
    /// chooses parents by them, and spot checks compare them.
    pub trials: Vec<f64>,
}

/// Everything on the wire.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Message {
    /// See [`Ready`].
    Ready(Ready),
    /// See [`Batch`].
    Batch(Batch),
    /// See [`Results`].
    Results(Results),
}

/// Why bytes could not be read as a message.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum DecodeError {
    /// The sender speaks another protocol version.
    #[error(
        "protocol version {got}, but this program speaks version {want}: run the same cambrain version everywhere"
    )]
    WrongVersion {
        /// The sender's version.
        got: u16,
        /// Ours.
        want: u16,
    },
    /// Too large to accept.
    #[error("message of {0} bytes is larger than the {MAX_MESSAGE_BYTES} accepted")]
    TooLarge(usize),
    /// Not a message of this protocol.
    #[error("malformed message ({len} bytes): {why}")]
    Malformed {
        /// Length of what arrived.
        len: usize,
        /// What the decoder said.
        why: String,
    },
}

/// The envelope bytes of `msg`.
pub fn encode(msg: &Message) -> Vec<u8> {
    // Sized first, so that the bytes are written once: growing the buffer
    // as it filled copied a batch of 16 genomes about ten times over.
    let size = postcard::experimental::serialized_size(msg).expect("messages always encode");
    let mut out = Vec::with_capacity(3 + size);
    out = postcard::to_extend(&PROTOCOL_VERSION, out).expect("a u16 always encodes");
    postcard::to_extend(msg, out).expect("messages always encode")
}

/// Reads an envelope: the version first, then the message.
pub fn decode(bytes: &[u8]) -> Result<Message, DecodeError> {
    let malformed = |why: String| DecodeError::Malformed { len: bytes.len(), why };
    if bytes.len() > MAX_MESSAGE_BYTES {
        return Err(DecodeError::TooLarge(bytes.len()));
    }
    let (version, rest) = postcard::take_from_bytes::<u16>(bytes).map_err(|e| malformed(format!("no version: {e}")))?;
    if version != PROTOCOL_VERSION {
        return Err(DecodeError::WrongVersion {
            got: version,
            want: PROTOCOL_VERSION,
        });
    }
    let (msg, tail) = postcard::take_from_bytes::<Message>(rest).map_err(|e| malformed(e.to_string()))?;
    if !tail.is_empty() {
        return Err(malformed(format!("{} bytes after the message", tail.len())));
    }
    Ok(msg)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reading a genome's segments as bytes changed no byte on the wire or
    /// in JSON: the same encoding as a plain `Vec<u8>`, at the varint
    /// length's boundaries too, and both decode to the same genome.
    #[test]
    fn genome_bytes_encode_as_a_plain_sequence() {
        #[derive(Serialize, Deserialize)]
        struct Plain {
            index: u32,
            seed: u64,
            segments: Vec<u8>,
        }
        for len in [0usize, 1, 127, 128, 300, 16_384] {
            let segments: Vec<u8> = (0..len).map(|i| (i * 37 % 128) as u8).collect();
            let g = Genome {
                index: 7,
                seed: u64::MAX - len as u64,
                segments: segments.clone(),
            };
            let p = Plain {
                index: 7,
                seed: u64::MAX - len as u64,
                segments,
            };
            let wire = postcard::to_allocvec(&g).unwrap();
            assert_eq!(wire, postcard::to_allocvec(&p).unwrap(), "postcard, {len} segments");
            assert_eq!(postcard::from_bytes::<Genome>(&wire).unwrap(), g);
            let json = serde_json::to_string(&g).unwrap();
            assert_eq!(json, serde_json::to_string(&p).unwrap(), "JSON, {len} segments");
            assert_eq!(serde_json::from_str::<Genome>(&json).unwrap(), g);
        }
        // A length that the bytes do not hold is an error, not a panic.
        let mut wire = postcard::to_allocvec(&Genome {
            index: 1,
            seed: 2,
            segments: vec![1; 200],
        })
        .unwrap();
        wire.truncate(wire.len() - 1);
        assert!(postcard::from_bytes::<Genome>(&wire).is_err());
    }

    #[test]
    fn validation_rounds_fall_between_their_generation_and_the_next() {
        let order = [
            (0, 0),
            (0, VALIDATION_ROUND),
            (0, 1),
            (0, 1 | VALIDATION_ROUND),
            (0, 2),
            (1, 0),
        ];
        let rounds: Vec<Round> = order
            .iter()
            .map(|&(stage, generation)| Round { stage, generation })
            .collect();
        for w in rounds.windows(2) {
            assert!(w[0] < w[1], "{w:?}");
        }
        assert_eq!(
            Round::of(1, 2, 3),
            Round {
                stage: 1 << 16 | 2,
                generation: 3
            }
        );
        assert_eq!(Round::of(1, 2, 3).module(), 1);
        assert!(Round::of(0, 0, VALIDATION_ROUND).is_validation());
    }

    #[test]
    fn hex_is_lower_case_two_digits_per_byte() {
        let all: Vec<u8> = (0..=255).collect();
        let want: String = all.iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(hex_bytes(&all), want);
        assert_eq!(hex_bytes(&[]), "");
    }

    #[test]
    fn wrong_version_is_named_before_the_body_is_read() {
        let mut bytes = postcard::to_allocvec(&7u16).unwrap();
        bytes.extend([0xff; 20]);
        assert_eq!(
            decode(&bytes),
            Err(DecodeError::WrongVersion {
                got: 7,
                want: PROTOCOL_VERSION
            })
        );
        let e = decode(&bytes).unwrap_err().to_string();
        assert!(
            e.contains("version 7") && e.contains(&format!("version {PROTOCOL_VERSION}")),
            "{e}"
        );
    }

    #[test]
    fn trailing_bytes_and_empty_input_are_malformed() {
        let mut b = encode(&Message::Ready(Ready {
            worker: "w".into(),
            capacity: 2,
            evaluator: "e".into(),
        }));
        b.push(0);
        assert!(matches!(decode(&b), Err(DecodeError::Malformed { .. })));
        assert!(matches!(decode(&[]), Err(DecodeError::Malformed { .. })));
    }
}
