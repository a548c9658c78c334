//! A store keeps one open file per shard: with the soft limit on open files below that,
//! opening it fails with an error that says why and what to do, and
//! `raise_open_file_limit` lifts the soft limit to the hard one. One test in its own
//! binary, since it changes the process's limit.

use std::sync::atomic::AtomicBool;

use features::store::dataset::raise_open_file_limit;
use features::store::{build_store, Dataset, StoreConfig, VecSource};
use features::testing::road_scene;

fn soft_limit() -> libc::rlimit {
    let mut l = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes the struct passed.
    assert_eq!(unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut l) }, 0);
    l
}

fn set_soft_limit(cur: u64) {
    let mut l = soft_limit();
    l.rlim_cur = cur as libc::rlim_t;
    // SAFETY: setrlimit reads the struct passed.
    assert_eq!(unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &l) }, 0);
}

fn open_descriptors() -> u64 {
    std::fs::read_dir("/proc/self/fd").unwrap().count() as u64
}

#[test]
fn too_few_file_descriptors_for_the_shards_is_a_clear_error_and_the_limit_can_be_raised() {
    let dir = tempfile::tempdir().unwrap();
    let units = (0..12)
        .map(|u| {
            (
                format!("unit-{u}"),
                vec![road_scene(&format!("s{u}"), u, 6, 1, 0)],
            )
        })
        .collect();
    build_store(
        dir.path(),
        &VecSource { units },
        &StoreConfig::default(),
        &|_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    let hard = soft_limit().rlim_max;
    // Room for what is open now and a few more, not for 12 shards.
    set_soft_limit(open_descriptors() + 4);
    let err = Dataset::open(dir.path()).unwrap_err().to_string();
    assert!(err.contains("one file open per shard"), "{err}");
    assert!(err.contains("ulimit -n"), "{err}");
    assert!(err.contains("shard-"), "names the shard file: {err}");
    assert_eq!(raise_open_file_limit().unwrap(), hard);
    let ds = Dataset::open(dir.path()).unwrap();
    assert_eq!(ds.num_scenarios(), 12);
}
