# The same point sets as vision/tests/cpd.rs, registered by pycpd (PyPI), for
# the CPD comparison; run outside CI:
#   python3 -m venv /tmp/pycpd-venv && /tmp/pycpd-venv/bin/pip install pycpd
#   mkdir -p /tmp/cpd-sets && CABLEBT_CPD_DUMP=/tmp/cpd-sets \
#     cargo test -p cablebt-vision --release --test cpd -- --nocapture --test-threads=1
#   /tmp/pycpd-venv/bin/python vision/benches/pycpd/compare.py /tmp/cpd-sets
# With a folder, the Rust tests' own point sets (the same noise draws, so the
# same iterations); without, numpy's draws of the same construction.
# Times: the median of 7 registrations, as the Rust tests print theirs.
import sys, time, numpy as np
from pycpd import DeformableRegistration

def curve(n):
    t = np.linspace(0, 1, n)
    return np.stack([0.1 + 0.3*t, 0.2 + 0.04*np.sin(6*t), np.full(n, 0.002)], 1)

def deform(p):
    return p + np.stack([0.008*np.sin(8*p[:,1]), 0.012*np.cos(5*p[:,0]), np.zeros(len(p))], 1)

dense = deform(curve(3000))
def off_curve(m):
    d = np.sqrt(((m[:,None,:]-dense[None,:,:])**2).sum(-1)).min(1)
    return d.mean(), d.max()

names = ["bend", "hidden stretch", "5 % outliers"]
if len(sys.argv) > 1:
    cases = {name: np.loadtxt(f"{sys.argv[1]}/{name}.txt") for name in names}
else:
    rng = np.random.default_rng(1)
    def targets(keep):
        c = curve(400); t = np.linspace(0,1,400)
        x = deform(c[keep(t)])
        return x + rng.normal(0, 0.0005, x.shape)
    cases = {
        "bend": targets(lambda t: np.ones_like(t, bool)),
        "hidden stretch": targets(lambda t: ~((t >= 0.45) & (t < 0.58))),
    }
    x = targets(lambda t: np.ones_like(t, bool))
    out = np.stack([rng.uniform(0.05,0.45,20), rng.uniform(0.1,0.3,20), rng.uniform(0,0.05,20)],1)
    cases["5 % outliers"] = np.vstack([x, out])
y = curve(60)
RUNS = 7
for name, x in cases.items():
    for label, kw in [("pycpd defaults (beta 2, lambda 2, w 0)", {}),
                      ("pycpd with cablebt's beta 0.02 m, lambda 2, w 0.2", dict(beta=0.02, alpha=2.0, w=0.2))]:
        times = []
        for _ in range(RUNS):
            reg = DeformableRegistration(X=x, Y=y, max_iterations=60, tolerance=1e-10, **kw)
            t0 = time.perf_counter(); ty, _ = reg.register(); times.append((time.perf_counter()-t0)*1e3)
        mean, mx = off_curve(ty)
        print(f"{name}: {label}: off the curve {mean*1e3:.2f} mm mean / {mx*1e3:.2f} mm max, "
              f"{reg.iteration} iterations, {sorted(times)[RUNS//2]:.1f} ms (median of {RUNS})")
