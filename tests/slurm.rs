//! `scripts/slurm/render-array.sh`, run for real: a one-machine Slurm cluster (munged,
//! slurmctld and slurmd started here with a generated slurm.conf — localhost, a private state
//! directory, free non-default ports), an array job of 3 parts and its merge job, and the
//! merged image compared bitwise with the single-machine render.
//!
//! Installs `slurm-wlm` and `munge` with apt-get when they are missing and this runs as root.
//! Where the daemons cannot be started the test is skipped with a message — except when the
//! environment variable `CI` is set: then a skip is a failure.

use std::collections::BTreeMap;
use std::io::Write;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use veach::image_io::{ChannelData, read_exr_channels};

const SCENE: &str = "veach-mis/scene.toml";
const RENDER: [&str; 10] = [
    "--width", "64", "--height", "48", "--spp", "16", "--seed", "11", "--aov", "all",
];
const PARTS: u32 = 3;

/// Skips the test (returns) with a message, or fails it in CI.
macro_rules! skip {
    ($($arg:tt)*) => {{
        let msg = format!($($arg)*);
        if std::env::var_os("CI").is_some() {
            panic!("the Slurm test cannot run, and in CI (CI is set) that is a failure: {msg}");
        }
        eprintln!("SKIPPED slurm test: {msg}");
        return;
    }};
}

fn have(program: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {program}")])
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

const PROGRAMS: [&str; 6] = [
    "munged",
    "slurmctld",
    "slurmd",
    "sbatch",
    "sinfo",
    "scancel",
];

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// Installs slurm-wlm and munge from the distribution's packages (Debian) if missing.
fn install() -> Result<(), String> {
    if PROGRAMS.iter().all(|p| have(p)) {
        return Ok(());
    }
    if !have("apt-get") || !is_root() {
        return Err(format!(
            "{} not installed, and cannot install them (needs apt-get and root)",
            PROGRAMS.join(", ")
        ));
    }
    eprintln!("slurm test: installing slurm-wlm and munge with apt-get");
    let apt = |args: &[&str]| {
        Command::new("apt-get")
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .output()
            .map_err(|e| format!("apt-get: {e}"))
    };
    let args = [
        "-y",
        "-qq",
        "install",
        "--no-install-recommends",
        "slurm-wlm",
        "munge",
    ];
    let mut out = apt(&args)?;
    if !out.status.success() {
        apt(&["-qq", "update"])?;
        out = apt(&args)?;
    }
    if !out.status.success() {
        return Err(format!(
            "apt-get install slurm-wlm munge failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    match PROGRAMS.iter().find(|p| !have(p)) {
        Some(p) => Err(format!(
            "{p} still missing after installing slurm-wlm and munge"
        )),
        None => Ok(()),
    }
}

/// The daemons this test started, stopped (by pid) when dropped, and their folder removed.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    daemons: Vec<(&'static str, Child)>,
}

impl Cluster {
    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    fn logs(&self) -> String {
        let mut s = String::new();
        for name in ["munged.log", "slurmctld.log", "slurmd.log"] {
            let text = std::fs::read_to_string(self.dir.join(name)).unwrap_or_default();
            let tail: Vec<&str> = text.lines().rev().take(15).collect();
            s += &format!("--- {name} (last lines)\n");
            for l in tail.iter().rev() {
                s += l;
                s += "\n";
            }
        }
        s
    }

    fn start(&mut self, name: &'static str, mut cmd: Command) -> Result<(), String> {
        let child = cmd
            .stdout(Stdio::null())
            .stderr(
                std::fs::File::create(self.dir.join(format!("{name}.stderr")))
                    .map_err(|e| e.to_string())?,
            )
            .spawn()
            .map_err(|e| format!("cannot start {name}: {e}"))?;
        self.daemons.push((name, child));
        Ok(())
    }

    /// Whether every daemon is still running (a daemon that exits at once failed to start).
    fn check_alive(&mut self) -> Result<(), String> {
        for (name, child) in &mut self.daemons {
            if let Ok(Some(status)) = child.try_wait() {
                let err = std::fs::read_to_string(self.dir.join(format!("{name}.stderr")))
                    .unwrap_or_default();
                return Err(format!("{name} exited ({status}): {err}"));
            }
        }
        Ok(())
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        // Cancel whatever is left of this cluster's jobs, then stop the daemons we started,
        // newest first, by their pids: SIGTERM, then SIGKILL after 5 s.
        let _ = self.command("scancel").arg("--user=root").output();
        for (_, child) in self.daemons.iter_mut().rev() {
            let _ = Command::new("kill")
                .args(["-TERM", &child.id().to_string()])
                .status();
            let start = Instant::now();
            while child.try_wait().ok().flatten().is_none() {
                if start.elapsed() > Duration::from_secs(5) {
                    let _ = child.kill();
                    let _ = child.wait();
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn free_port() -> Result<u16, String> {
    let l = TcpListener::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
    Ok(l.local_addr().map_err(|e| e.to_string())?.port())
}

fn hostname() -> String {
    Command::new("hostname")
        .arg("-s")
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|h| !h.is_empty())
        .or_else(|| {
            std::fs::read_to_string("/proc/sys/kernel/hostname")
                .ok()
                .and_then(|h| h.trim().split('.').next().map(str::to_string))
        })
        .unwrap_or_else(|| "localhost".into())
}

fn wait_for(what: &str, timeout: Duration, mut ready: impl FnMut() -> bool) -> Result<(), String> {
    let start = Instant::now();
    while !ready() {
        if start.elapsed() > timeout {
            return Err(format!("{what}: not ready after {timeout:?}"));
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    Ok(())
}

/// Starts munged, slurmctld and slurmd in a fresh folder under the temporary directory (short
/// paths: a unix socket path has at most 107 bytes).
fn start_cluster() -> Result<Cluster, String> {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    let dir = std::env::temp_dir().join(format!("veach-slurm-{}-{nanos}", std::process::id()));
    for sub in ["", "state", "spool", "munge"] {
        std::fs::create_dir_all(dir.join(sub)).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let mut cluster = Cluster {
        conf: dir.join("slurm.conf"),
        dir: dir.clone(),
        daemons: Vec::new(),
    };
    // munge: a private key, socket, pid and seed file.
    let key = dir.join("munge/munge.key");
    let mut bytes = vec![0u8; 1024];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut bytes))
        .map_err(|e| format!("/dev/urandom: {e}"))?;
    std::fs::write(&key, &bytes).map_err(|e| e.to_string())?;
    let chmod = |mode: &str, p: &Path| {
        Command::new("chmod")
            .arg(mode)
            .arg(p)
            .status()
            .map_err(|e| e.to_string())
    };
    chmod("600", &key)?;
    chmod("755", &dir.join("munge"))?;
    let socket = dir.join("munge/munge.socket");
    let mut munged = Command::new("munged");
    munged
        .args(["-F", "-f"])
        .arg(format!("--socket={}", socket.display()))
        .arg(format!("--key-file={}", key.display()))
        .arg(format!("--log-file={}", dir.join("munged.log").display()))
        .arg(format!(
            "--pid-file={}",
            dir.join("munge/munged.pid").display()
        ))
        .arg(format!(
            "--seed-file={}",
            dir.join("munge/munged.seed").display()
        ));
    cluster.start("munged", munged)?;
    wait_for("munged", Duration::from_secs(10), || socket.exists())?;
    cluster.check_alive()?;

    let host = hostname();
    let (ctld_port, slurmd_port) = (free_port()?, free_port()?);
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let d = dir.display();
    let conf = format!(
        "ClusterName=veachtest
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={socket}
SlurmUser=root
SlurmdUser=root
StateSaveLocation={d}/state
SlurmdSpoolDir={d}/spool
SlurmctldPidFile={d}/slurmctld.pid
SlurmdPidFile={d}/slurmd.pid
SlurmctldLogFile={d}/slurmctld.log
SlurmdLogFile={d}/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
MinJobAge=30
NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN
PartitionName=veach Nodes={host} Default=YES MaxTime=10 State=UP
",
        socket = socket.display()
    );
    std::fs::File::create(&cluster.conf)
        .and_then(|mut f| f.write_all(conf.as_bytes()))
        .map_err(|e| e.to_string())?;
    let mut ctld = cluster.command("slurmctld");
    ctld.arg("-D").arg("-f").arg(&cluster.conf);
    cluster.start("slurmctld", ctld)?;
    std::thread::sleep(Duration::from_millis(500));
    let mut slurmd = cluster.command("slurmd");
    slurmd.arg("-D").arg("-f").arg(&cluster.conf);
    cluster.start("slurmd", slurmd)?;
    let node_idle = |c: &Cluster| {
        c.command("sinfo")
            .args(["-h", "-o", "%t"])
            .output()
            .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
    };
    let ready = wait_for("the Slurm node", Duration::from_secs(30), || {
        node_idle(&cluster)
    });
    if let Err(e) = ready.and_then(|_| cluster.check_alive()) {
        return Err(format!("{e}\n{}", cluster.logs()));
    }
    Ok(cluster)
}

fn channel_bits(path: &Path) -> BTreeMap<String, Vec<u32>> {
    read_exr_channels(path)
        .unwrap_or_else(|e| panic!("{e}"))
        .channels
        .into_iter()
        .map(|(name, data)| {
            let bits = match data {
                ChannelData::F32(v) => v.into_iter().map(f32::to_bits).collect(),
                ChannelData::U32(v) => v,
            };
            (name, bits)
        })
        .collect()
}

#[test]
fn slurm_array_job_renders_parts_and_merges_them_bitwise() {
    let start = Instant::now();
    if let Err(e) = install() {
        skip!("{e}");
    }
    let cluster = match start_cluster() {
        Ok(c) => c,
        Err(e) => skip!("cannot start a one-machine Slurm cluster: {e}"),
    };
    eprintln!(
        "slurm test: cluster up in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    let root = env!("CARGO_MANIFEST_DIR");
    let scene = format!("{root}/assets/{SCENE}");
    let veach = env!("CARGO_BIN_EXE_veach");
    let work = cluster.dir.join("work");
    std::fs::create_dir_all(&work).unwrap();

    // The single-machine render.
    let single = work.join("single.exr");
    let out = Command::new(veach)
        .args(["render", &scene])
        .args(RENDER)
        .arg("-q")
        .arg("-o")
        .arg(&single)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // The array job and the merge job, waited for.
    let merged = work.join("merged.exr");
    let png = work.join("merged.png");
    let submit = Instant::now();
    let mut script = cluster.command("bash");
    script
        .arg(format!("{root}/scripts/slurm/render-array.sh"))
        .args(["-n", &PARTS.to_string(), "--wait", "--veach", veach])
        .arg("--sbatch-arg=--time=5")
        .arg("-o")
        .arg(&merged)
        .arg("--png")
        .arg(&png)
        .arg("--dir")
        .arg(work.join("parts"))
        .arg("--")
        .arg(&scene)
        .args(RENDER)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = script.spawn().unwrap();
    let timeout = Duration::from_secs(90);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if submit.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            let squeue = cluster
                .command("squeue")
                .output()
                .map(|o| o.stdout)
                .unwrap_or_default();
            panic!(
                "the Slurm jobs did not finish in {timeout:?}\nsqueue:\n{}\n{}",
                String::from_utf8_lossy(&squeue),
                cluster.logs()
            );
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let output = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    let job_logs: String = std::fs::read_dir(work.join("parts"))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter(|e| e.path().extension().is_some_and(|x| x == "log"))
                .map(|e| {
                    format!(
                        "--- {}\n{}",
                        e.path().display(),
                        std::fs::read_to_string(e.path()).unwrap_or_default()
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    assert!(
        status.success(),
        "render-array.sh failed ({status}):\n{stdout}\n{}\n{job_logs}\n{}",
        String::from_utf8_lossy(&output.stderr),
        cluster.logs()
    );
    assert!(
        stdout.contains("array job") && stdout.contains("merge job"),
        "{stdout}"
    );
    let jobs_time = submit.elapsed();
    // Every task rendered its own part, and the merge job merged them.
    for k in 0..PARTS {
        let log = std::fs::read_to_string(work.join(format!("parts/part-{k}.log"))).unwrap();
        assert!(
            log.contains(&format!("part {k}/{PARTS}")),
            "part {k}: {log}"
        );
    }
    let merge_log = std::fs::read_to_string(work.join("parts/merge.log")).unwrap();
    assert!(merge_log.contains("merged 3 parts"), "{merge_log}");
    assert!(png.exists());

    let (a, b) = (channel_bits(&single), channel_bits(&merged));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the merged EXR has other channels"
    );
    assert!(
        a == b,
        "the Slurm-merged image differs from the single-machine render"
    );
    eprintln!(
        "slurm test: jobs {:.1} s, total {:.1} s",
        jobs_time.as_secs_f64(),
        start.elapsed().as_secs_f64()
    );
    drop(cluster);
}
