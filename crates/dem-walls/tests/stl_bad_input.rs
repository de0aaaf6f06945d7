//! Malformed STL files: each kind gives its documented message (exact text, as listed in
//! `docs/bad-input.md`), and a fuzz run (proptest: random bytes, mutated valid binary and ASCII files)
//! finds no panic: the reader returns `Ok` or a typed [`WallError`] for every input.

use dem_walls::bucket::box_mesh;
use dem_walls::{read_stl_bytes, write_stl_bytes, StlOptions, WallError};
use glam::DVec3;
use proptest::prelude::*;

/// A valid binary STL: the 12 triangles of a 0.5 x 1 x 2 m box.
fn good_binary() -> Vec<u8> {
    write_stl_bytes(
        &box_mesh(DVec3::ZERO, DVec3::new(0.5, 1.0, 2.0)).unwrap(),
        1.0,
    )
    .unwrap()
}

const GOOD_ASCII: &str = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";

fn message(bytes: &[u8]) -> String {
    read_stl_bytes(bytes, &StlOptions::default())
        .map(|_| "Ok".to_string())
        .unwrap_or_else(|e| e.to_string())
}

#[test]
fn each_malformed_stl_gives_the_documented_message() {
    let good = good_binary();
    assert_eq!(good.len(), 84 + 12 * 50);
    assert_eq!(message(&good), "Ok");
    assert_eq!(message(GOOD_ASCII.as_bytes()), "Ok");
    // truncated binary: the last record cut by 7 bytes
    assert_eq!(
        message(&good[..good.len() - 7]),
        "truncated binary STL: 677 bytes, but 84 + 50 x 12 = 684 expected"
    );
    // truncated inside the header
    assert_eq!(
        message(&good[..40]),
        "STL too short: 40 bytes, a binary STL has at least 84"
    );
    assert_eq!(
        message(b""),
        "STL too short: 0 bytes, a binary STL has at least 84"
    );
    // wrong triangle count: the header says 13, 12 records follow
    let mut count = good.clone();
    count[80..84].copy_from_slice(&13u32.to_le_bytes());
    assert_eq!(
        message(&count),
        "binary STL header says 13 triangles, the file holds 12"
    );
    // NaN vertex: triangle 2, corner 1, x
    let mut nan = good.clone();
    let corner = 84 + 2 * 50 + 12 + 12;
    nan[corner..corner + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let m = message(&nan);
    eprintln!("NaN vertex: {m}");
    assert!(
        m.starts_with("STL triangle 2 corner 1 is not finite: [NaN, "),
        "{m}"
    );
    // infinite vertex in ASCII: stl_io refuses it while parsing
    let inf = GOOD_ASCII.replacen("vertex 1 0 0", "vertex inf 0 0", 1);
    assert_eq!(
        message(inf.as_bytes()),
        "ASCII STL syntax error: triangle 0: expected finite f32, got inf which is Infinite"
    );
    // zero-area face: triangle 3 with all corners at its first
    let mut flat = good.clone();
    let rec = 84 + 3 * 50 + 12;
    let first: Vec<u8> = flat[rec..rec + 12].to_vec();
    flat[rec + 12..rec + 24].copy_from_slice(&first);
    flat[rec + 24..rec + 36].copy_from_slice(&first);
    assert_eq!(
        message(&flat),
        "degenerate mesh element 3: area or length 0e0"
    );
    // collinear corners in ASCII (non-zero edges, zero area)
    let line = GOOD_ASCII.replacen("vertex 0 1 0", "vertex 2 0 0", 1);
    assert_eq!(
        message(line.as_bytes()),
        "degenerate mesh element 0: area or length 0e0"
    );
    // text garbage
    assert_eq!(
        message(b"hello, this is not a mesh"),
        "not an STL file: text that does not start with `solid` (\"hello, this is not a mes\"...)"
    );
    // ASCII STL with a word for a number
    let m = message(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 zero 0\n");
    eprintln!("ASCII syntax: {m}");
    assert!(m.starts_with("ASCII STL syntax error: "), "{m}");
    // binary garbage of a plausible length that is not 84 + 50 n
    let noise: Vec<u8> = (0..300u32).map(|i| (i * 7919 % 251) as u8 | 0x80).collect();
    let m = message(&noise);
    eprintln!("binary noise: {m}");
    assert!(
        m.starts_with("truncated binary STL: 300 bytes") || m.starts_with("binary STL header says"),
        "{m}"
    );
    // a bad scale is named
    assert!(read_stl_bytes(
        &good,
        &StlOptions {
            scale: 0.0,
            ..StlOptions::default()
        }
    )
    .is_err());
}

/// The reader must not panic; whatever it returns is `Ok` or a [`WallError`] of an STL kind.
fn no_panic(bytes: &[u8]) -> Result<(), TestCaseError> {
    let out = std::panic::catch_unwind(|| read_stl_bytes(bytes, &StlOptions::default()));
    match out {
        Err(_) => Err(TestCaseError::fail(format!(
            "panicked on {} bytes: {:?}",
            bytes.len(),
            &bytes[..bytes.len().min(120)]
        ))),
        Ok(Ok(_)) => Ok(()),
        Ok(Err(e)) => {
            prop_assert!(
                matches!(
                    e,
                    WallError::StlTooShort { .. }
                        | WallError::StlTruncated { .. }
                        | WallError::StlCountMismatch { .. }
                        | WallError::StlNotStl { .. }
                        | WallError::StlSyntax { .. }
                        | WallError::StlNonFinite { .. }
                        | WallError::DegenerateElement { .. }
                        | WallError::Core(_)
                        | WallError::EmptyMesh
                        | WallError::NonFiniteVertex { .. }
                        | WallError::IndexOutOfRange { .. }
                ),
                "{e:?}"
            );
            Ok(())
        }
    }
}

proptest! {
    // a few seconds in the dev profile: 256 cases per strategy
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        no_panic(&bytes)?;
    }

    #[test]
    fn random_text_after_solid_never_panics(
        body in proptest::collection::vec(
            prop_oneof![
                Just("facet normal 0 0 1\n".to_string()),
                Just("outer loop\n".to_string()),
                Just("endloop\n".to_string()),
                Just("endfacet\n".to_string()),
                Just("endsolid\n".to_string()),
                (any::<f32>(), any::<f32>(), any::<f32>()).prop_map(|(a, b, c)| format!("vertex {a} {b} {c}\n")),
                "[ -~]{0,20}\n",
            ],
            0..40,
        )
    ) {
        no_panic(format!("solid fuzz\n{}", body.concat()).as_bytes())?;
    }

    #[test]
    fn mutated_binary_never_panics(
        edits in proptest::collection::vec((0usize..684, any::<u8>()), 1..12),
        cut in 0usize..700,
    ) {
        let mut b = good_binary();
        for (i, v) in edits {
            b[i] = v;
        }
        b.truncate(cut.max(1));
        no_panic(&b)?;
        // the header count alone changed, full length kept
    }

    #[test]
    fn mutated_ascii_never_panics(
        edits in proptest::collection::vec((0usize..GOOD_ASCII.len(), any::<u8>()), 1..8),
        cut in 0usize..GOOD_ASCII.len() + 1,
    ) {
        let mut b = GOOD_ASCII.as_bytes().to_vec();
        for (i, v) in edits {
            b[i] = v;
        }
        b.truncate(cut);
        no_panic(&b)?;
    }
}
