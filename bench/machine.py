"""What a benchmark records besides its times: the CPU model, the git state of the checkout, and a
network's multiply-adds."""
import platform
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def git(*args) -> str | None:
    """git's answer in the checkout, None where there is no git or no checkout (a GPU image, a copy)."""
    try:
        r = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout.strip() if r.returncode == 0 else None


def forward_macs(net, n_freqs: int) -> int:
    """Multiply-accumulates of one forward pass per sample (convolutions and the fc layer) of a
    network taking (B, n_freqs) features; the network is left in the mode it was in."""
    import torch
    from torch import nn
    macs = []

    def hook(m, inp, out):
        if isinstance(m, nn.Conv1d):
            macs.append(out[0].numel() * m.in_channels // m.groups * m.kernel_size[0])
        else:
            macs.append(m.in_features * m.out_features)

    hooks = [m.register_forward_hook(hook) for m in net.modules() if isinstance(m, (nn.Conv1d, nn.Linear))]
    training = net.training
    with torch.no_grad():
        net.eval()(torch.rand(1, n_freqs))
    net.train(training)
    for h in hooks:
        h.remove()
    return sum(macs)
