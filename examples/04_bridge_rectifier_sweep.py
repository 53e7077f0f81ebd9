"""A bridge rectifier's DC transfer curve, from a netlist.

Four piecewise-linear diodes (VF = 0.7 V, RON = 0.05 ohm) feed a floating
1 kOhm load from a grounded source with 1 ohm of source resistance. The
source is swept from -10 V to 10 V; each step is a mixed LCP (node voltages
and source currents free, one complementarity row per diode) warm-started
from the previous step's diode states, so only the steps where a diode
changes state need a pivot. The load voltage must be the full-wave
rectified ``(|V1| - 2 VF) RL / (RL + RS + 2 RON)`` above ``2 VF`` and zero
below; the script checks that at every step and exits 1 if it does not
hold or a step is not verified.

Run: python examples/04_bridge_rectifier_sweep.py [--out DIR] [--steps N] [--no-plot]
(the plot goes to out/bridge_rectifier_sweep.png; out/ is git-ignored; without
matplotlib the plot is skipped with a note).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from binlin import MissingDependencyError
from binlin.circuits import Circuit

NETLIST = """Bridge rectifier
* source, with its internal resistance
V1 s 0 DC 10
RS s a 1
* the bridge: D1/D4 conduct for V1 > 0, D2/D3 for V1 < 0
D1 a p DBRIDGE
D2 0 p DBRIDGE
D3 n a DBRIDGE
D4 n 0 DBRIDGE
* the load floats: no resistor ties p or n to ground
RL p n 1kOhm
.model DBRIDGE D(VF=0.7 RON=0.05)
.end
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out", help="folder for the PNG (default out/)")
    ap.add_argument("--steps", type=int, default=401, help="sweep steps (default 401)")
    ap.add_argument("--no-plot", action="store_true", help="skip the plot (no matplotlib needed)")
    args = ap.parse_args()

    circuit = Circuit.from_netlist(NETLIST)
    values = np.linspace(-10.0, 10.0, args.steps)
    sweep = circuit.dc_sweep("V1", values)  # progress bar when run in a terminal
    vout = sweep.voltages["p"] - sweep.voltages["n"]
    expected = np.maximum(np.abs(values) - 1.4, 0.0) * 1e3 / (1e3 + 1.0 + 0.1)
    err = float(np.abs(vout - expected).max())
    verified = all(p.success for p in sweep.points)
    changes = int(np.count_nonzero(sweep.iterations))
    print(f"{circuit!r}: {len(sweep)} steps, all verified: {verified}")
    print(f"pivots in all: {int(sweep.iterations.sum())} (steps that needed any: {changes})")
    print(f"max |v_load - closed form| = {err:.2e} V")
    for x in (-10.0, -1.0, 0.0, 1.0, 5.0, 10.0):
        k = int(np.argmin(np.abs(values - x)))
        on = [d for d, s in sweep[k].diode_states.items() if s == "on"] or "none"
        print(f"  V1 = {values[k]:6.2f} V: v(p) - v(n) = {vout[k]:7.4f} V, conducting: {on}")
    if not args.no_plot:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        path = out / "bridge_rectifier_sweep.png"
        try:
            sweep.plot(
                signals=[("p", "n"), "s"],
                title="Bridge rectifier: VF = 0.7 V, RON = 0.05 ohm, RL = 1 kOhm",
                filename=str(path),
            )
            print(f"wrote {path}")
        except MissingDependencyError:
            print("matplotlib is not installed: no plot (pip install 'binlin[plot]')")
    return 0 if verified and err < 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main())
