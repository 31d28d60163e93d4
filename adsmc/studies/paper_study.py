"""The paper's simulation study (section 4, Table 2), reproduced on both paper models:
eq. (28) with Table 1 (:class:`adsmc.PaperTwoDof`) and the URDF fixture ``paper_2dof``.

The scenario is :func:`adsmc.paper.paper_scenario`; what the paper leaves open and what we
chose is :func:`adsmc.paper.choices`, printed with the results.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..checks import POSITIVE, choice, flag, number, one_line
from ..checks import path as check_path
from ..io import check_outputs, json_ready, write_atomic
from ..robots import source_files
from ..paper import MODELS, TABLE2, choices, paper_model, paper_scenario
from ..paper.disturbance import D1_AMPLITUDE
from ..paper.scenario import DURATION
from ..sim.metrics import settling_text
from ..sim.plants import plant_in_words
from ..sim.scenario import PLANTS

__all__ = ["paper_runs", "paper_table", "run_paper_study"]

STEADY_AFTER = 1.0  # [s]: the RMSE is also split into t < 1 s (transient) and t >= 1 s
CONTROLLERS = ("adsmc", "smc")


def paper_runs(duration: float = DURATION, models=MODELS, plant: str = "pinocchio", gains=None):
    """Yield (model name, controller name, Result) for every model and both controllers,
    each on the paper's scenario of that model, its plant stepped by ``plant``
    (:meth:`adsmc.Scenario.stepped_by`), with ``gains`` over the paper's
    (:meth:`adsmc.Scenario.with_gains`)."""
    for name in models:
        scenario = paper_scenario(paper_model(name), duration).stepped_by(plant).with_gains(gains or {})
        for label in CONTROLLERS:
            yield name, label, scenario.run(scenario.controller(label))


def _split(duration: float) -> float:
    """Where the RMSE is split into transient and steady parts [s]."""
    return min(STEADY_AFTER, duration / 2)


def _row(model: str, controller: str, result) -> dict:
    split = _split(result.t[-1])
    whole, steady = result.metrics(), result.metrics(after=split)
    transient = np.sqrt(np.mean(result.e[result.t < split] ** 2, axis=0))
    gains = result.info["gains"]
    row = {"model": model, "controller": controller, "joints": list(result.joint_names), "gains": gains,
           "file_terms": result.info["file_terms"], "flags": [flag.as_data() for flag in result.flags]}
    row.update({key: value.tolist() for key, value in whole.items()})
    row["rmse_transient"] = transient.tolist()
    row["rmse_steady"] = steady["rmse"].tolist()
    row["estimate"] = _estimate_of_steady_error(controller, gains)
    return row


def _estimate_of_steady_error(controller: str, gains: dict) -> list[float]:
    """The steady error under the paper's d1 = (0.1, 0.05) cos 0.5t with v = x2, as an
    RMS [rad]: d1 / c for SMC, d1 / (1 + h / Delta) for ADSMC, with the run's ``gains``
    (docs/paper-notes.md, "Classic SMC keeps a steady error under d1")."""
    def gain(name):
        return np.broadcast_to(np.asarray(gains[name], dtype=float), (2,))

    rate = gain("c") if controller == "smc" else 1 + gain("h") / gain("boundary")
    return (np.array(D1_AMPLITUDE) / rate / math.sqrt(2)).tolist()


def paper_table(rows: list[dict], split: float = STEADY_AFTER) -> str:
    """Table 2 side by side with the paper's values."""
    lines = [
        f"{'model':<12} {'ctrl':<6} {'joint':>5} {'settling [s]':>13} {'paper':>8} {'RMSE [rad]':>11} {'paper':>8} "
        f"{'MSE [rad²]':>11} {f'RMSE t<{split:g}s':>10} {f'RMSE t>={split:g}s':>11} {'estimate':>9}"
    ]
    for row in rows:
        paper, estimate = TABLE2[row["controller"]], row["estimate"]
        for j in range(2):
            lines.append(
                f"{row['model']:<12} {row['controller']:<6} {j + 1:>5} {settling_text(row['settling_time'][j], 4):>13} "
                f"{paper['settling_time'][j]:>8.4g} {row['rmse'][j]:>11.4g} {paper['e_mse'][j]:>8.4g} "
                f"{row['mse'][j]:>11.3g} {row['rmse_transient'][j]:>10.4g} {row['rmse_steady'][j]:>11.4g} {estimate[j]:>9.3g}"
            )
    lines.append("RMSE t<, t>= and estimate in rad; estimate: steady RMS error from d1 alone: d1/(c sqrt 2) for SMC, "
                 "d1/((1 + h/Delta) sqrt 2) for ADSMC, with the run's gains "
                 '(docs/paper-notes.md, "Classic SMC keeps a steady error under d1")')
    return "\n".join(lines)


def run_paper_study(out_dir: str | Path = "adsmc-paper", json_path=None, figures: bool = True, duration: float = DURATION,
                    html: bool = True, echo=print, plant: str = "pinocchio", gains=None) -> dict:
    """Run the study, print the table and our choices, write into ``out_dir`` the figures
    and one offline HTML playback per run (eq. (28) runs drawn on the fixture's geometry,
    the same arm) and, with ``json_path``, every printed number. ``plant``: what steps
    the plant, ``"pinocchio"`` or one of MuJoCo's (``"mujoco"``, ``"mujoco-euler"``,
    ``"mujoco-implicitfast"``: :data:`adsmc.sim.scenario.PLANTS`); MuJoCo runs the URDF
    fixture only, since eq. (28) in closed form has no body to simulate. ``gains``: per
    controller name, gains set over the paper's (``{"adsmc": {"delta": 20.0}}``); the
    gains of every run are in its row of the JSON.

    Returns
    -------
    dict
        The JSON document.

    Raises
    ------
    InputError
        A bad argument; OutputError for an output that cannot be written (checked first).
    """
    out_dir = check_path("out_dir", out_dir)
    figures, html = flag("figures", figures), flag("html", html)
    duration = number("duration", duration, POSITIVE, "s")
    models = MODELS if choice("plant", plant, tuple(PLANTS)) == "pinocchio" else ("paper_2dof",)
    inputs = source_files(paper_model("paper_2dof"))  # the fixture's files: read, never written
    outputs = {"the JSON": json_path}
    for model in models:
        if figures:
            outputs[f"the comparison figure of {model}"] = out_dir / f"{model}_comparison.png"
        for controller in CONTROLLERS:
            if figures:
                outputs[f"the figure of {controller} on {model}"] = out_dir / f"{model}_{controller}.png"
            if html:
                outputs[f"the page of {controller} on {model}"] = out_dir / f"{model}_{controller}.html"
    outputs = check_outputs(outputs, inputs, out_dir if figures or html else None)
    rows, arm, engine, by_model = [], paper_model("paper_2dof") if html else None, None, {}
    for model, controller, result in paper_runs(duration, models, plant, gains):
        rows.append(_row(model, controller, result))
        engine = result.info["plant"]
        by_model.setdefault(model, {})[controller] = result
        if figures and len(by_model[model]) == len(CONTROLLERS):  # every controller on the same axes
            from ..plots import plot_comparison, save_figure

            save_figure(plot_comparison(by_model.pop(model), f"The paper's study on {model}"),
                        outputs[f"the comparison figure of {model}"])
        if figures:
            from ..plots import save_figure

            save_figure(result.plot(zoom=(0.0, 0.5)), outputs[f"the figure of {controller} on {model}"])
        if html:
            from ..viz import export_html

            export_html(arm, result, outputs[f"the page of {controller} on {model}"], title=f"{result.controller} on {model}")
    if plant == "pinocchio":
        echo("The paper's study (Liu, Liu, Sheng 2020, Table 2) on eq. (28) and on the URDF fixture")
    else:
        echo(f"The paper's study (Liu, Liu, Sheng 2020, Table 2) on the URDF fixture, stepped by {plant_in_words(engine)}; "
             "eq. (28) in closed form has no body for MuJoCo to simulate")
    echo(paper_table(rows, _split(duration)))
    echo("Our choices where the paper is silent:")
    chosen = choices(duration, plant_in_words(engine))
    for item in chosen:
        echo(f"  - {item}")
    written = [kind for kind, wanted in (("figures", figures), ("HTML playback", html)) if wanted]
    if written:
        said = " and ".join(written)
        echo(one_line(f"{said[0].upper()}{said[1:]}: {out_dir}/"))  # str.capitalize would write "Html"
    document = json_ready({"runs": rows, "paper": TABLE2, "choices": list(chosen), "duration": duration, "plant": engine})
    if json_path is not None:
        write_atomic(json_path, json.dumps(document, indent=2, allow_nan=False) + "\n")
    return document
