//! Mutation fuzzing of the two mesh readers and the case parser, on stable
//! Rust: random byte flips, cuts, duplications and token swaps of real
//! inputs. Every input must give Ok or a one-line error, never a panic.
//! `MPM_FUZZ_ITERS` sets the mutations per seed input (default 3000).

use mpm::case::Case;
use mpm::mesh::gmsh;
use std::path::Path;

/// xorshift64*: reproducible, no dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const TOKENS: &[&[u8]] = &[
    b"0",
    b"-1",
    b"1e308",
    b"nan",
    b"inf",
    b"18446744073709551615",
    b"2147483648",
    b"$EndNodes",
    b"$Elements",
    b"\n",
    b" ",
    b"\"",
    b"=",
    b"[",
    b"]",
];

fn mutate(rng: &mut Rng, seed: &[u8]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        if v.is_empty() {
            break;
        }
        let at = rng.below(v.len());
        match rng.below(6) {
            0 => v[at] ^= 1 << rng.below(8),
            1 => v.truncate(at),
            2 => {
                let len = rng.below(64).min(v.len() - at);
                let chunk = v[at..at + len].to_vec();
                let to = rng.below(v.len());
                v.splice(to..to, chunk);
            }
            3 => {
                let t = TOKENS[rng.below(TOKENS.len())];
                let end = (at + 1 + rng.below(8)).min(v.len());
                v.splice(at..end, t.iter().copied());
            }
            4 => {
                let end = (at + rng.below(32)).min(v.len());
                v.drain(at..end);
            }
            _ => v[at] = rng.below(256) as u8,
        }
    }
    v
}

fn iterations() -> usize {
    std::env::var("MPM_FUZZ_ITERS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000)
}

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures")
            .join(name),
    )
    .unwrap()
}

/// What any accepted mesh must be: cells of positive area, counter-clockwise,
/// on nodes that exist, with neighbours that see each other.
fn check_accepted(m: &mpm::mesh::Mesh, k: usize) {
    for c in 0..m.n_cells() {
        let n = m.kinds[c].nodes();
        assert!(
            m.cells[c][..n].iter().all(|&i| (i as usize) < m.n_nodes()),
            "iteration {k}: cell {c} on a node that is not there"
        );
        let area = mpm::shape::signed_area(&m.corners(c)[..n]);
        assert!(
            area > 0.0 && (area - m.areas[c]).abs() <= 1e-9 * area.abs(),
            "iteration {k}: cell {c} area {area} vs {}",
            m.areas[c]
        );
        for e in 0..n {
            let nb = m.neighbours[c][e];
            assert!(
                nb == mpm::mesh::NONE || m.neighbours[nb as usize].contains(&(c as u32)),
                "iteration {k}: neighbours of {c} and {nb} disagree"
            );
        }
    }
}

fn fuzz_mesh(seed_name: &str, rng_seed: u64) {
    let seed = fixture(seed_name);
    let (reference, _) = gmsh::parse(Path::new("seed.msh"), &seed).expect("the seed file reads");
    let mut rng = Rng(rng_seed);
    let (mut ok, mut err, mut same) = (0, 0, 0);
    for k in 0..iterations() {
        let input = mutate(&mut rng, &seed);
        let r = std::panic::catch_unwind(|| {
            gmsh::parse(Path::new("fuzz.msh"), &input).map_err(|e| e.to_string())
        });
        match r {
            Ok(Ok((m, _))) => {
                check_accepted(&m, k);
                same += (m.cells == reference.cells && m.nodes == reference.nodes) as usize;
                ok += 1;
            }
            Ok(Err(msg)) => {
                assert!(
                    msg.starts_with("fuzz.msh: ") && !msg.contains('\n'),
                    "iteration {k}: {msg}"
                );
                err += 1;
            }
            Err(_) => {
                let path = std::env::temp_dir().join(format!("mpm-fuzz-crash-{seed_name}-{k}.msh"));
                std::fs::write(&path, &input).unwrap();
                panic!(
                    "{seed_name}: iteration {k} panicked; input saved to {}",
                    path.display()
                );
            }
        }
    }
    eprintln!("{seed_name}: {ok} accepted ({same} the same mesh), {err} refused");
    // the mutations reach both outcomes: a fuzzer that only ever hits one
    // tests little
    assert!(
        err > iterations() / 10 && ok > 0,
        "{ok} accepted, {err} refused"
    );
}

#[test]
fn fuzz_msh41_ascii() {
    fuzz_mesh("mixed-41-ascii.msh", 0x41a5);
}

#[test]
fn fuzz_msh41_binary() {
    fuzz_mesh("mixed-41-binary.msh", 0x41b1);
}

#[test]
fn fuzz_msh41_renumbered() {
    fuzz_mesh("renumbered-41-binary.msh", 0x41c3);
}

#[test]
fn fuzz_msh22_ascii() {
    fuzz_mesh("mixed-22-ascii.msh", 0x22a5);
}

#[test]
fn fuzz_msh22_binary() {
    fuzz_mesh("mixed-22-binary.msh", 0x22b1);
}

#[test]
fn fuzz_case_parser() {
    let seed = mpm::case::DEFAULT_CASE.as_bytes();
    let mut rng = Rng(0xca5e);
    let mut accepted = 0;
    for k in 0..iterations() {
        let input = mutate(&mut rng, seed);
        let text = String::from_utf8_lossy(&input).to_string();
        let r = std::panic::catch_unwind(|| {
            Case::parse(Path::new("fuzz.toml"), &text, &[])
                .map(|_| ())
                .map_err(|e| e.to_string())
        });
        match r {
            Ok(Ok(())) => accepted += 1,
            Ok(Err(msg)) => assert!(
                msg.starts_with("fuzz.toml: ") && !msg.contains('\n'),
                "iteration {k}: {msg}"
            ),
            Err(_) => panic!("case parser panicked on iteration {k}: {text:?}"),
        }
    }
    assert!(
        accepted > 0 && accepted < iterations(),
        "{accepted} accepted"
    );
}
