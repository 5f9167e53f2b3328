"""``python -m thesis_lib.models build``: compile the fused CGLSTM kernel now (``make venv``
does), so the first notebook does not spend ~40 s on it."""

import sys

from thesis_lib.models.cosine_gate import extension_dir, fused_kernels

if __name__ == "__main__":
    if sys.argv[1:] != ["build"]:
        sys.exit("usage: python -m thesis_lib.models build")
    ok = fused_kernels() is not None
    print(f"fused CGLSTM kernel: {f'ready in {extension_dir()}' if ok else 'unavailable'}")
    sys.exit(0 if ok else 1)
