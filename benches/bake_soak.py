#!/usr/bin/env python3
"""Soak benchmark for `kiln bake` (issue 17): one run over N generated small assets.

Usage: benches/bake_soak.py [KILN] [COUNTS...]   (default: target/release/kiln, 50 100 250 500)

Each asset is a copy of fixtures/crate/crate_low.obj (its own UVs) with a 32x32 AO map, in its
own folder. For each N, one `kiln bake <root> --force --quiet --jobs 2` is run and
this prints its peak RSS (wait4 ru_maxrss), the most file descriptors it had open at once
(sampled from /proc/<pid>/fd every 5 ms) and its wall time. Peak RSS and fds should stay flat
as N grows; time should grow linearly.
"""
import os, shutil, subprocess, sys, tempfile, time

repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
kiln = sys.argv[1] if len(sys.argv) > 1 else os.path.join(repo, "target/release/kiln")
counts = [int(a) for a in sys.argv[2:]] or [50, 100, 250, 500]
low = open(os.path.join(repo, "fixtures/crate/crate_low.obj"), "rb").read()
config = b'schema = 1\n[inputs]\nlow = "low.obj"\n[atlas]\nuse_existing_uvs = true\n[maps.ao]\nsamples = 4\nresolution = 32\n'

print(f"{'assets':>6} {'peak RSS MiB':>12} {'max fds':>7} {'seconds':>8} {'ms/asset':>8}")
for n in counts:
    root = tempfile.mkdtemp(prefix="kiln-soak-")
    open(os.path.join(root, ".git"), "w").close()
    for i in range(n):
        d = os.path.join(root, f"a{i:04}")
        os.mkdir(d)
        open(os.path.join(d, "low.obj"), "wb").write(low)
        open(os.path.join(d, f"a{i:04}.bake.toml"), "wb").write(config)
    args = [kiln, "bake", root, "--out", os.path.join(root, "out"), "--force", "--quiet", "--jobs", "2"]
    start = time.monotonic()
    p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    max_fds = 0
    while True:
        pid, status, usage = os.wait4(p.pid, os.WNOHANG)
        if pid:
            break
        try:
            max_fds = max(max_fds, len(os.listdir(f"/proc/{p.pid}/fd")))
        except OSError:
            pass
        time.sleep(0.005)
    seconds = time.monotonic() - start
    if os.waitstatus_to_exitcode(status) != 0:
        sys.exit(f"kiln bake failed for {n} assets: {p.stderr.read().decode()}")
    print(f"{n:>6} {usage.ru_maxrss / 1024:>12.1f} {max_fds:>7} {seconds:>8.2f} {1000 * seconds / n:>8.1f}")
    shutil.rmtree(root)
