//! `texkit noise`.

use super::*;

#[test]
fn noise_reproduces_perlins_reference_values() {
    let dir = scratch("noise");
    let input = dir.join("p.csv");
    std::fs::write(&input, "x,y,z\n3.14,42,7\n-4.2,10,6\n\n0,0,0\n").unwrap();
    let o = texkit_ok(&["noise", "--input", s(&input)]);
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        "value\n0.13691995878400012\n0.14208000000000043\n0\n"
    );
    let out = dir.join("g.csv");
    texkit_ok(&[
        "noise",
        "--kind",
        "turbulence",
        "--octaves",
        "4",
        "--gradient",
        "--input",
        s(&input),
        "-o",
        s(&out),
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.starts_with("value,dx,dy,dz\n") && text.lines().count() == 4,
        "{text}"
    );
    for kind in ["perlin1985", "fbm"] {
        let o = texkit_ok(&["noise", "--kind", kind, "--seed", "3", "--input", s(&input)]);
        assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 4);
    }
    std::fs::write(&input, "x,y\n1,2\n").unwrap();
    texkit_fails_with(&["noise", "--input", s(&input)], "expected x,y,z");
    std::fs::write(&input, "x,y,z\n1,nan,2\n").unwrap();
    texkit_fails_with(
        &["noise", "--input", s(&input)],
        "p.csv:2: not a valid CSV file: 'nan' in column y is not a finite number",
    );
    texkit_fails_with(
        &["noise", "--kind", "simplex", "--input", s(&input)],
        "perlin1985",
    );
}
