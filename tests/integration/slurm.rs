//! The shard/merge path under a real scheduler: a single-node Slurm on this machine runs
//! `scripts/slurm/sweep.sbatch` as a 3-task job array and `scripts/slurm/merge.sbatch` after it
//! (`afterok`), and the merged files equal a single run byte for byte.
//!
//! Runs only where `sbatch` exists (Debian's slurm-wlm and munge); otherwise it prints why it
//! is skipped, unless SWARMFIELD_REQUIRE_SLURM=1 (CI) makes that a failure. It starts munged,
//! slurmctld and slurmd with a minimal slurm.conf for this host (state and spool in a temporary
//! folder) and stops them, by process id, when it ends.

use crate::support::bin;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn have(cmd: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {cmd}")])
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Daemons started by the test, stopped when it ends (also on a failed assertion).
struct Daemons(Vec<Child>, Vec<PathBuf>);

impl Drop for Daemons {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
        // Forked daemons write their pid files.
        for p in &self.1 {
            if let Ok(pid) = std::fs::read_to_string(p) {
                if let Ok(pid) = pid.trim().parse::<i32>() {
                    let _ = Command::new("kill").arg(pid.to_string()).status();
                }
            }
        }
    }
}

fn sh(cmd: &str) -> String {
    let out = Command::new("sh").args(["-c", cmd]).output().unwrap();
    assert!(
        out.status.success(),
        "`{cmd}` failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn wait_for(what: &str, limit: Duration, mut ok: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !ok() {
        assert!(t0.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(300));
    }
}

#[test]
fn a_slurm_job_array_and_merge_equal_a_single_run() {
    if !have("sbatch") || !have("slurmctld") || !have("munged") {
        assert!(
            std::env::var("SWARMFIELD_REQUIRE_SLURM").as_deref() != Ok("1"),
            "SWARMFIELD_REQUIRE_SLURM=1 but sbatch/slurmctld/munged are not installed"
        );
        println!("skipped: no Slurm here (install slurm-wlm and munge to run this test)");
        return;
    }
    let t = tempfile::tempdir().unwrap();
    let dir = t.path();
    // munged (as the munge user) must reach its socket folder below this one.
    sh(&format!("chmod 755 {}", dir.display()));
    let mut d = Daemons(Vec::new(), Vec::new());

    // munge: a key owned by munge, the daemon as the munge user.
    if !Path::new("/etc/munge/munge.key").exists() {
        sh("mkdir -p /etc/munge && dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null && chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key");
    }
    let munge_dir = dir.join("munge");
    std::fs::create_dir_all(&munge_dir).unwrap();
    sh(&format!("chown munge:munge {}", munge_dir.display()));
    let socket = munge_dir.join("munge.socket");
    let munge_pid = munge_dir.join("munged.pid");
    let m = Command::new("runuser")
        .args(["-u", "munge", "--", "munged", "--foreground", "--socket"])
        .arg(&socket)
        .arg("--pid-file")
        .arg(&munge_pid)
        .arg("--seed-file")
        .arg(munge_dir.join("seed"))
        .arg("--log-file")
        .arg(munge_dir.join("log"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start munged");
    d.0.push(m);
    // runuser does not pass a kill on to munged: it is stopped by its pid file.
    d.1.push(munge_pid.clone());
    wait_for("munged", Duration::from_secs(20), || socket.exists());

    // slurm.conf for this host: its name, CPUs and memory as slurmd reports them.
    let node = sh("slurmd -C | head -n 1");
    let host = sh("hostname -s").trim().to_string();
    assert!(node.contains(&format!("NodeName={host}")), "{node}");
    for sub in ["state", "spool", "log"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    let conf = dir.join("slurm.conf");
    std::fs::write(
        &conf,
        format!(
            "ClusterName=swarmfield\nSlurmctldHost={host}\nSlurmUser=root\nSlurmdUser=root\n\
             AuthType=auth/munge\nAuthInfo=socket={sock}\n\
             ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\n\
             SchedulerType=sched/builtin\nReturnToService=2\nMpiDefault=none\n\
             StateSaveLocation={state}\nSlurmdSpoolDir={spool}\n\
             SlurmctldPidFile={state}/slurmctld.pid\nSlurmdPidFile={spool}/slurmd.pid\n\
             SlurmctldLogFile={log}/slurmctld.log\nSlurmdLogFile={log}/slurmd.log\n\
             SlurmctldPort=16817\nSlurmdPort=16818\n\
             JobCompType=jobcomp/none\nAccountingStorageType=accounting_storage/none\n\
             {node}\nPartitionName=main Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
            sock = socket.display(),
            state = dir.join("state").display(),
            spool = dir.join("spool").display(),
            log = dir.join("log").display(),
            node = node.trim(),
        ),
    )
    .unwrap();
    let env = [("SLURM_CONF", conf.as_os_str().to_owned())];
    for daemon in ["slurmctld", "slurmd"] {
        let c = Command::new(daemon)
            .args(["-D", "-f"])
            .arg(&conf)
            .envs(env.clone())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("start {daemon}: {e}"));
        d.0.push(c);
    }
    wait_for("the node to be idle", Duration::from_secs(60), || {
        Command::new("sinfo")
            .args(["-h", "-o", "%T"])
            .envs(env.clone())
            .output()
            .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("idle"))
    });

    // The array and the merge, with the scripts the docs show.
    let scripts = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm");
    let runs = dir.join("runs");
    let exe = env!("CARGO_BIN_EXE_swarmfield");
    let export = format!(
        "ALL,SWARMFIELD={exe},CANDIDATES=30,FIELDS=3,SEED=4,BACKEND=cpu,RUNS={}",
        runs.display()
    );
    let sbatch = |args: &[&str], script: &str| -> String {
        let out = Command::new("sbatch")
            .args(["--parsable", "--export", &export, "--chdir"])
            .arg(dir)
            .args(["-o", &format!("{}/%x-%A_%a.out", dir.join("log").display())])
            .args(args)
            .arg(scripts.join(script))
            .envs(env.clone())
            .output()
            .expect("sbatch");
        assert!(
            out.status.success(),
            "sbatch {script}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout)
            .trim()
            .split(';')
            .next()
            .unwrap()
            .to_string()
    };
    let array = sbatch(&["--array=1-3", "--cpus-per-task=1"], "sweep.sbatch");
    let dep = format!("--dependency=afterok:{array}");
    sbatch(&[&dep], "merge.sbatch");
    let merged = runs.join("all");
    wait_for("the merge job", Duration::from_secs(150), || {
        merged.join("sweep.json").exists()
            && !Command::new("squeue")
                .args(["-h"])
                .envs(env.clone())
                .output()
                .is_ok_and(|o| !o.stdout.is_empty())
    });

    // The same sweep in one run.
    let single = dir.join("single");
    let out = bin()
        .args([
            "sweep",
            "--candidates",
            "30",
            "--fields",
            "3",
            "--seed",
            "4",
            "--backend",
            "cpu",
            "-q",
            "--out",
        ])
        .arg(&single)
        .output()
        .unwrap();
    assert!(out.status.success());
    for f in ["candidates.csv", "fields.json", "best.toml"] {
        assert_eq!(
            std::fs::read(merged.join(f)).unwrap(),
            std::fs::read(single.join(f)).unwrap(),
            "{f}"
        );
    }
    drop(d);
}
