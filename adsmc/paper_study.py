"""The paper's simulation study (section 4, Table 2), reproduced on both paper models:
eq. (28) with Table 1 (:class:`adsmc.PaperTwoDof`) and the URDF fixture ``paper_2dof``.

Scenario (GUIDE §1-2): q(0) = (0.05, 0.1) rad, v(0) = 0; the paper's d1 and d2; the
sensor returns v = x2; ADSMC with the paper's gains and sat; classic SMC (30) with sgn.
What the paper leaves open and what we chose is :data:`CHOICES`, printed with the results.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .controllers import ADSMC, ClassicSMC
from .disturbances import Sensor, paper_disturbance
from .dynamics import PaperTwoDof
from .io import check_writable, json_ready, write_atomic
from .robots import load_robot
from .simulate import simulate
from .trajectories import Sinusoid

__all__ = ["CHOICES", "MODELS", "PAPER_TABLE2", "paper_model", "paper_reference", "paper_runs", "paper_table", "run_paper_study", "smc_f_half"]

#: Table 2 of the paper, joint 1 / joint 2: settling time [s] and "E_MSE (rad)", an RMS
PAPER_TABLE2 = {
    "smc": {"settling_time": [0.5384, 0.4544], "e_mse": [0.01976, 0.01843]},
    "adsmc": {"settling_time": [0.01774, 0.03014], "e_mse": [0.002778, 0.004691]},
}
Q0, V0 = (0.05, 0.1), (0.0, 0.0)
DURATION = 10.0
STEADY_AFTER = 1.0  # [s]: the RMSE is also split into t < 1 s (transient) and t >= 1 s

CHOICES = (
    "desired trajectory q_d(t) = (sin t, sin t) rad (Figure 2 is not in the text)",
    f"run length {DURATION:g} s, controller at 1 kHz with zero-order hold, plant by RK4 (solver not given)",
    "classic SMC: f_mid = 0, f_half = max |d2_i| along the reference (f_p, f_m not given)",
    "settling time: first time after which |e| stays within 4 % of the peak |q_d| (definition not given)",
    "E_MSE (rad) compared with our RMSE; the MSE [rad^2] is given beside it",
    "d2 = (0.01 sin 0.5t / m11(q), 0.01 cos 0.5t / m22(q)) with M of the model being simulated",
)

MODELS = ("PaperTwoDof", "paper_2dof")


def paper_model(name: str):
    """``"PaperTwoDof"`` (eq. (28), Table 1) or ``"paper_2dof"`` (the URDF fixture)."""
    return PaperTwoDof() if name == "PaperTwoDof" else load_robot("paper_2dof")


def paper_reference() -> Sinusoid:
    """q_d(t) = (sin t, sin t) [rad]: our choice (Figure 2 is not in the text)."""
    return Sinusoid(np.zeros(2), 1.0, 1 / (2 * math.pi))


def smc_f_half(model, reference, duration: float) -> np.ndarray:
    """The bound of |d2_i| along the reference: SMC's f_half (GUIDE §2.5)."""
    d2 = paper_disturbance(model).d2
    times = np.linspace(0.0, duration, 2001)
    q_d = reference.sample(times)[0]
    return np.abs([d2(t, q, None) for t, q in zip(times, q_d)]).max(axis=0)


def paper_runs(duration: float = DURATION, models=MODELS):
    """Yield (model name, controller name, Result) for every model and both controllers."""
    for name in models:
        model = paper_model(name)
        reference = paper_reference()
        controllers = {"adsmc": ADSMC(model), "smc": ClassicSMC(model, f_half=smc_f_half(model, reference, duration))}
        for label, controller in controllers.items():
            result = simulate(
                model, controller, reference, duration, q0=Q0, v0=V0,
                disturbance=paper_disturbance(model), sensor=Sensor(velocity="state"),
            )
            yield name, label, result


def _split(duration: float) -> float:
    """Where the RMSE is split into transient and steady parts [s]."""
    return min(STEADY_AFTER, duration / 2)


def _row(model: str, controller: str, result) -> dict:
    split = _split(result.t[-1])
    whole, steady = result.metrics(), result.metrics(after=split)
    transient = np.sqrt(np.mean(result.e[result.t < split] ** 2, axis=0))
    row = {"model": model, "controller": controller}
    row.update({key: value.tolist() for key, value in whole.items()})
    row["rmse_transient"] = transient.tolist()
    row["rmse_steady"] = steady["rmse"].tolist()
    return row


def _estimate_of_steady_error(controller: str) -> list[float]:
    """GUIDE §2.7: the steady error amplitude under d1 = (0.1, 0.05) cos 0.5t with v = x2,
    as an RMS: d1 / c for SMC, d1 / (1 + h / Delta) for ADSMC."""
    d1 = np.array([0.1, 0.05])
    gain = 4.0 if controller == "smc" else 1 + 2.0 / 0.01
    return (d1 / gain / math.sqrt(2)).tolist()


def paper_table(rows: list[dict], split: float = STEADY_AFTER) -> str:
    """Table 2 side by side with the paper's values."""
    def fmt(x):
        return "never" if x is None or not math.isfinite(x) else f"{x:.4g}"

    lines = [
        f"{'model':<12} {'ctrl':<6} {'joint':>5} {'settling [s]':>13} {'paper':>8} {'RMSE [rad]':>11} {'paper':>8} "
        f"{'MSE [rad²]':>11} {f'RMSE t<{split:g}s':>10} {f'RMSE t>={split:g}s':>11} {'estimate':>9}"
    ]
    for row in rows:
        paper = PAPER_TABLE2[row["controller"]]
        estimate = _estimate_of_steady_error(row["controller"])
        for j in range(2):
            lines.append(
                f"{row['model']:<12} {row['controller']:<6} {j + 1:>5} {fmt(row['settling_time'][j]):>13} "
                f"{paper['settling_time'][j]:>8.4g} {row['rmse'][j]:>11.4g} {paper['e_mse'][j]:>8.4g} "
                f"{row['mse'][j]:>11.3g} {row['rmse_transient'][j]:>10.4g} {row['rmse_steady'][j]:>11.4g} {estimate[j]:>9.3g}"
            )
    lines.append("estimate: steady RMS error from d1 alone (GUIDE §2.7): d1/(c sqrt 2) for SMC, d1/((1 + h/Delta) sqrt 2) for ADSMC")
    return "\n".join(lines)


def run_paper_study(out_dir: str | Path = "adsmc-paper", json_path=None, figures: bool = True, duration: float = DURATION,
                    html: bool = True, echo=print) -> dict:
    """Run the study, print the table and our choices, write into ``out_dir`` the figures
    and one offline HTML playback per run (eq. (28) runs drawn on the fixture's geometry,
    the same arm) and, with ``json_path``, every printed number. Returns the JSON document."""
    out_dir = Path(out_dir)
    if json_path is not None:
        check_writable(json_path)
    if figures or html:
        out_dir.mkdir(parents=True, exist_ok=True)
    rows, arm = [], load_robot("paper_2dof") if html else None
    for model, controller, result in paper_runs(duration):
        rows.append(_row(model, controller, result))
        if figures:
            from .plots import save_figure

            save_figure(result.plot(zoom=(0.0, 0.5)), out_dir / f"{model}_{controller}.png")
        if html:
            from .viz import export_html

            export_html(arm, result, out_dir / f"{model}_{controller}.html",
                        title=f"{result.controller} on {model}")
    echo("The paper's study (Liu, Liu, Sheng 2020, Table 2) on eq. (28) and on the URDF fixture")
    echo(paper_table(rows, _split(duration)))
    echo("Our choices where the paper is silent:")
    for choice in CHOICES:
        echo(f"  - {choice}")
    written = [kind for kind, wanted in (("figures", figures), ("HTML playback", html)) if wanted]
    if written:
        echo(f"{' and '.join(written).capitalize()}: {out_dir}/")
    document = json_ready({"runs": rows, "paper": PAPER_TABLE2, "choices": list(CHOICES), "duration": duration})
    if json_path is not None:
        write_atomic(json_path, json.dumps(document, indent=2) + "\n")
    return document
