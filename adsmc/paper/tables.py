"""The paper's tables as data (Liu, Liu, Sheng 2020).

Table 1: the parameters a1..a8 of eq. (28) and their ± column, which the paper prints in
units of 1e-3; stored here in SI units (a1..a6 [kg·m^2], a7, a8 [N·m]).
Table 2: settling time [s] and "E_MSE (rad)" of each controller, joint 1 / joint 2; the
E_MSE is a root mean square (docs/paper-notes.md, "E_MSE is an RMS").
"""

from __future__ import annotations

import numpy as np

__all__ = ["TABLE1", "TABLE1_RANGE", "TABLE2", "table1"]

TABLE1 = (6.11e-3, -2.89e-3, -4.24e-3, 3.01e-3, 2.05e-3, 1.92e-3, 1.60e-3, -8.32e-3)
TABLE1_RANGE = (0.9e-3, 0.43e-3, 1.01e-3, 0.52e-3, 0.15e-3, 0.23e-3, 0.05e-3, 2.78e-3)

TABLE2 = {
    "smc": {"settling_time": [0.5384, 0.4544], "e_mse": [0.01976, 0.01843]},
    "adsmc": {"settling_time": [0.01774, 0.03014], "e_mse": [0.002778, 0.004691]},
}


def table1() -> tuple[np.ndarray, np.ndarray]:
    """Table 1 in SI units: (nominal a1..a8, their ± half-widths), fresh arrays."""
    return np.array(TABLE1), np.array(TABLE1_RANGE)
