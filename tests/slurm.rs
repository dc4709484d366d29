//! Issue 31: a sweep on a real Slurm cluster. `scripts/slurm-cluster` starts a one-node cluster
//! (Debian's slurm-wlm and munge, as root, in namespaces of its own, nothing left behind), the
//! sweep goes in as a job array of shards (`launch_scripts/slurm/sweep.sbatch`) with the merge
//! after it (`merge.sbatch`, `--dependency=afterok`), squeue says when they are done, Slurm's
//! job completion log that every job completed, and the merged aggregate is the one-machine
//! sweep's, byte for byte.

use crate::util::{evoswarm_bin, need, ok, same_files};
use std::path::Path;
use std::process::Command;

/// What the cluster runs: the array, the merge after it, squeue until both are gone, then
/// every job's state from the completion log (`JobCompLoc`).
const SUBMIT: &str = r#"
set -euo pipefail
cd "$WORK"
jid=$(sbatch --parsable --array=1-3 --cpus-per-task=1 "$SLURM_SCRIPTS/sweep.sbatch" "$WORK/sweep" $SWEEP_ARGS)
mid=$(sbatch --parsable --dependency=afterok:$jid "$SLURM_SCRIPTS/merge.sbatch" "$WORK/sweep" $SWEEP_ARGS)
echo "array job $jid, merge job $mid"
for _ in $(seq 600); do
    left=$(squeue --noheader --jobs "$jid,$mid" --format='%i %T %r')
    [ -z "$left" ] && break
    if grep -q DependencyNeverSatisfied <<<"$left"; then
        echo "a shard failed: $left"; tail -n 30 slurm-*.out; exit 1
    fi
    sleep 0.5
done
[ -z "$left" ] || { echo "still queued after 5 minutes: $left"; exit 1; }
grep -o 'JobId=[0-9]* .*JobState=[A-Z_]*' "$SLURM_DIR/jobcomp.log" | sed 's/ UserId.*JobState=/ /'
"#;

#[test]
fn a_sweep_as_a_slurm_job_array_merges_into_the_sweep_on_one_machine() {
    need(&["slurmctld"], "slurm-wlm");
    need(&["munged"], "munge");
    let work = crate::util::tmp("slurm", "work");
    std::fs::create_dir_all(&work).unwrap();
    let args = crate::run::SWEEP[1..].join(" ");
    // The sweep on one machine.
    let whole = work.join("whole");
    let mut a = crate::run::SWEEP.to_vec();
    a.extend(["--jobs", "1", "--out", whole.to_str().unwrap()]);
    ok(&a);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cluster = work.join("cluster");
    let o = Command::new(root.join("scripts/slurm-cluster"))
        .arg(&cluster)
        .args(["bash", "-c", SUBMIT])
        .env("WORK", &work)
        .env("SLURM_DIR", &cluster)
        .env("SLURM_SCRIPTS", root.join("launch_scripts/slurm"))
        .env("SWEEP_ARGS", &args)
        .env("EVOSWARM", evoswarm_bin())
        .output()
        .expect("run scripts/slurm-cluster");
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    println!("{out}{err}");
    if o.status.code() == Some(77) {
        // The cluster cannot run here (not root, no namespaces): said, not failed.
        eprintln!("skipped: {}", err.trim());
        return;
    }
    assert!(
        o.status.success(),
        "the cluster's run failed:\n{out}\n{err}"
    );
    // Three array tasks and the merge, each completed by Slurm's account.
    let completed = out.lines().filter(|l| l.ends_with(" COMPLETED")).count();
    assert_eq!(completed, 4, "{out}");
    // Shards 1/3, 2/3 and 3/3 each ran their runs, and the merge is the one-machine sweep.
    for i in 1..=3 {
        assert!(work.join(format!("sweep-{i}/sweep.toml")).exists());
    }
    same_files(
        &whole,
        &work.join("sweep"),
        &["aggregate.csv", "points.csv", "fig11.svg"],
    );
    // Nothing of the cluster is left running.
    let ps = Command::new("pgrep")
        .args(["-f", cluster.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        ps.stdout.is_empty(),
        "left running: {}",
        String::from_utf8_lossy(&ps.stdout)
    );
    std::fs::remove_dir_all(&work).unwrap();
}
