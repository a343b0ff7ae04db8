#!/usr/bin/env python3
"""Time to quality of distributed CEMRRL runs against actor processes and update ratio.

Each run is `cemrrl train` (the launcher, faithful mode) on one config; every checkpoint it
writes is validated at once (`cemrrl eval` on validation seeds, never the test seeds) and the
run is stopped at the first checkpoint at or above the target success, or at the caps.
Wall time to quality = that checkpoint file's mtime minus the launch time, so it includes
start-up and the validation that shares the CPU (the same for every point).

  python3 tools/time_to_quality.py --out runs/ttq [--seeds 1,2,3]

Writes <out>/ttq.csv (one row per run) and prints a table of means over seeds."""
import argparse, csv, os, signal, statistics, subprocess, sys, time

RATIOS = {"1": (1, 8), "1/2": (2, 4), "1/4": (4, 2)}  # name: (steps_per_update N, AC updates U)


def validate(cemrrl, ckpt, humans, episodes):
    out = subprocess.run([cemrrl, "eval", "--checkpoint", ckpt, "--humans", str(humans),
                          "--episodes", str(episodes), "--seed", "2000000000"],
                         capture_output=True, text=True, check=True).stdout
    rows = [l for l in out.splitlines() if l.startswith("| ") and "|" in l[2:]]
    return float(rows[-1].split("|")[4].split("±")[0])  # success %


def one_run(a, actors, ratio, seed):
    n, u = RATIOS[ratio]
    run_id = f"a{actors}-r{ratio.replace('/', '_')}-s{seed}"
    run_dir = os.path.join(a.out, run_id)
    cmd = [a.cemrrl, "train", "--config", a.config, "--algo", a.algo, "--episodes",
           str(a.max_episodes), "--eval-episodes", "0", "--actors", str(actors),
           "--keep-checkpoints", "0", "--run-id", run_id, "--runs-dir", a.out,
           "--max-seconds", str(a.max_seconds), "--set", f"seed={seed}",
           "--set", f"intrinsic.steps_per_update={n}", "--set", f"sac.ac_updates_per_episode={u}",
           "--set", f"train.checkpoint_every_episodes={a.every}"]
    t0 = time.time()
    log = open(os.path.join(a.out, run_id + ".log"), "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    seen, reached = set(), None
    ckdir = os.path.join(run_dir, "checkpoints")
    while reached is None:
        done = proc.poll() is not None
        files = []
        if os.path.isdir(ckdir):
            for f in os.listdir(ckdir):
                stem = f[len("learner-"):-len(".ckpt")] if f.startswith("learner-") else ""
                if f.endswith(".ckpt") and stem.isdigit() and int(stem) not in seen:
                    files.append((int(stem), os.path.join(ckdir, f)))
        for ep, path in sorted(files):
            seen.add(ep)
            wall = os.path.getmtime(path) - t0
            success = validate(a.cemrrl, path, a.humans, a.val_episodes)
            print(f"  {run_id}: episode {ep}, {wall:.0f} s, validation {success:.1f} %", flush=True)
            if success >= a.target:
                reached = (ep, wall, success)
                break
        if done:
            break
        time.sleep(1)
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        proc.wait()
    steps = 0
    metrics = os.path.join(run_dir, "learner_metrics.csv")
    if reached and os.path.exists(metrics):
        with open(metrics) as f:
            steps = sum(int(r["steps"]) for r in csv.DictReader(f) if int(r["episode"]) < reached[0])
    return {"actors": actors, "ratio": ratio, "seed": seed, "N": n, "U": u,
            "reached": int(reached is not None), "episodes": reached[0] if reached else "",
            "env_steps": steps if reached else "", "wall_s": f"{reached[1]:.1f}" if reached else "",
            "validation": reached[2] if reached else "", "run_s": f"{time.time() - t0:.1f}"}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--cemrrl", default="build/bin/cemrrl")
    p.add_argument("--config", default="deploy/configs/default.pbtxt")
    p.add_argument("--algo", default="cemrrl")
    p.add_argument("--out", required=True)
    p.add_argument("--seeds", default="1,2,3")
    p.add_argument("--actors", default="1,2,4")
    p.add_argument("--ratios", default="1,1/2,1/4")
    p.add_argument("--humans", type=int, default=0)
    p.add_argument("--target", type=float, default=90.0)
    p.add_argument("--val-episodes", type=int, default=100)
    p.add_argument("--every", type=int, default=100)
    p.add_argument("--max-episodes", type=int, default=2000)
    p.add_argument("--max-seconds", type=float, default=600)
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(a.out, "ttq.csv")
    done = set()
    if os.path.exists(path):  # resumable: finished points are kept
        with open(path) as f:
            done = {(int(r["actors"]), r["ratio"], int(r["seed"])) for r in csv.DictReader(f)}
    for seed in map(int, a.seeds.split(",")):
        for ratio in a.ratios.split(","):
            for actors in map(int, a.actors.split(",")):
                if (actors, ratio, seed) in done:
                    continue
                row = one_run(a, actors, ratio, seed)
                new = not os.path.exists(path)
                with open(path, "a", newline="") as f:
                    w = csv.DictWriter(f, fieldnames=list(row))
                    if new:
                        w.writeheader()
                    w.writerow(row)
                print(row, flush=True)


if __name__ == "__main__":
    main()
