"""The PyTorch peer of `levelsets siren train`: the same SIREN (3 sine layers, omega0 = 30, the
paper's initialisation), the same batch (half cloud points, half uniform in [-1, 1]^3), the same
four-term SDF loss through a double backward, Adam at lr 1e-4, on the CPU.

  python siren_torch.py speed --cloud C.xyz [--widths 64,128,256] [--steps 20] [--threads 2]
      steps per second per width, one JSON line per width
  python siren_torch.py fit --cloud C.xyz --width W --seconds T --points P.npy --out V.npy
      train for T seconds, then write the field (cloud units) at P's points
"""
import argparse, json, math, time
import numpy as np
import torch


class Sine(torch.nn.Module):
    def __init__(self, n_in, n_out, first, omega0=30.0):
        super().__init__()
        self.lin = torch.nn.Linear(n_in, n_out)
        self.omega0 = omega0
        with torch.no_grad():
            b = 1.0 / n_in if first else math.sqrt(6.0 / n_in) / omega0
            self.lin.weight.uniform_(-b, b)

    def forward(self, x):
        return torch.sin(self.omega0 * self.lin(x))


def siren(width, layers=3):
    mods = [Sine(3, width, True)] + [Sine(width, width, False) for _ in range(layers - 1)]
    out = torch.nn.Linear(width, 1)
    with torch.no_grad():
        b = math.sqrt(6.0 / width) / 30.0
        out.weight.uniform_(-b, b)
    return torch.nn.Sequential(*mods, out)


def load_cloud(path):
    a = np.loadtxt(path, comments="#", dtype=np.float64)
    p, n = a[:, :3], a[:, 3:6]
    lo, hi = p.min(0), p.max(0)
    centre, scale = (lo + hi) / 2, 2.0 / (hi - lo).max()
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    return torch.tensor((p - centre) * scale, dtype=torch.float32), torch.tensor(n, dtype=torch.float32), centre, scale


def step(net, opt, pts, nrm, batch):
    half = batch // 2
    idx = torch.randint(0, pts.shape[0], (half,))
    x = torch.cat([pts[idx], torch.rand(batch - half, 3) * 2 - 1]).requires_grad_(True)
    on = torch.zeros(batch, dtype=torch.bool)
    on[:half] = True
    n = torch.cat([nrm[idx], torch.zeros(batch - half, 3)])
    f = net(x)[:, 0]
    g = torch.autograd.grad(f, x, torch.ones_like(f), create_graph=True)[0]
    zero = torch.zeros_like(f)
    sdf = torch.where(on, f, zero).abs().mean() * 3e3
    inter = torch.where(on, zero, torch.exp(-1e2 * f.abs())).mean() * 1e2
    normal = torch.where(on, 1 - torch.nn.functional.cosine_similarity(g, n, dim=-1), zero).mean() * 1e2
    eik = (g.norm(dim=-1) - 1).abs().mean() * 5e1
    loss = sdf + inter + normal + eik
    opt.zero_grad()
    loss.backward()
    opt.step()
    return loss.item()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["speed", "fit"])
    ap.add_argument("--cloud", required=True)
    ap.add_argument("--widths", default="64,128,256")
    ap.add_argument("--width", type=int, default=128)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=300)
    ap.add_argument("--batch", type=int, default=10000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--points")
    ap.add_argument("--out")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    pts, nrm, centre, scale = load_cloud(a.cloud)
    if a.mode == "speed":
        for w in [int(v) for v in a.widths.split(",")]:
            net = siren(w)
            opt = torch.optim.Adam(net.parameters(), lr=1e-4)
            for _ in range(3):
                step(net, opt, pts, nrm, a.batch)
            t = time.perf_counter()
            for _ in range(a.steps):
                step(net, opt, pts, nrm, a.batch)
            dt = time.perf_counter() - t
            print(json.dumps({"peer": "pytorch", "torch": torch.__version__, "width": w, "batch": a.batch,
                              "steps_per_second": a.steps / dt, "threads": a.threads}), flush=True)
    else:
        net = siren(a.width)
        opt = torch.optim.Adam(net.parameters(), lr=1e-4)
        t, n, loss = time.perf_counter(), 0, float("nan")
        while time.perf_counter() - t < a.seconds:
            loss = step(net, opt, pts, nrm, a.batch)
            n += 1
        q = np.load(a.points).astype(np.float64)
        with torch.no_grad():
            x = torch.tensor((q - centre) * scale, dtype=torch.float32)
            v = torch.cat([net(c)[:, 0] for c in torch.split(x, 65536)]).numpy() / scale
        np.save(a.out, v.astype(np.float32))
        print(json.dumps({"peer": "pytorch", "width": a.width, "steps": n, "seconds": a.seconds, "final_loss": loss}))


if __name__ == "__main__":
    main()
