//! Replays the `query` fuzz target's corpus (`tests/data/fuzz/query` of
//! the library crate) on stable Rust: each query is a status the server
//! would answer with, never a panic.

#[test]
fn every_query_in_the_corpus_is_answered() {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../texkit/tests/data/fuzz/query");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(files.len() >= 9);
    let mut statuses = Vec::new();
    for f in &files {
        let q = String::from_utf8_lossy(&std::fs::read(f).unwrap()).into_owned();
        let answer = std::panic::catch_unwind(|| texkit_cli::serve::check_query(&q));
        let (status, _) = answer.unwrap_or_else(|_| panic!("{} panicked", f.display()));
        statuses.push((
            f.file_name().unwrap().to_string_lossy().into_owned(),
            status,
        ));
    }
    let of = |n: &str| statuses.iter().find(|(f, _)| f == n).unwrap().1;
    assert_eq!(of("ewa.txt"), 200, "{statuses:?}");
    assert_eq!(of("traversal.txt"), 404);
    assert_eq!(of("budget.txt"), 413);
    assert_eq!(of("unknown_key.txt"), 400);
    assert_eq!(of("bounds.txt"), 400);
}
