"""A 3D picture of each scenario at t = 0: spheres, walls, bonds, initial velocities.

pyvista renders off-screen (VTK ≥ 9.4 falls back to EGL or OSMesa without a display; Debian's
``libosmesa6``). It runs in a child process (``python -m comparisons.scene3d IN.json OUTDIR``) so
that a VTK crash or its stderr chatter cannot take the report down; when pyvista is missing or
cannot render, a matplotlib 3D picture is drawn instead and the report says why.
"""

from __future__ import annotations

import base64
import io
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from own_solver import strict_json

TIMEOUT_S = 180.0
SIZE = (640, 420)


def _extent(scenario: Mapping[str, Any]) -> tuple[np.ndarray, float]:
    pos = np.array([s["position_m"] for s in scenario["spheres"]], float)
    rad = np.array([s["radius_m"] for s in scenario["spheres"]], float)
    lo, hi = (pos - rad[:, None]).min(0), (pos + rad[:, None]).max(0)
    return (lo + hi) / 2, float(max(np.max(hi - lo), 4 * rad.max()))


def _wall_patch(wall: Mapping[str, Any], centre: np.ndarray, size: float):
    n = np.asarray(wall["normal"], float)
    n = n / np.linalg.norm(n)
    p = np.asarray(wall["point_m"], float)
    c = centre - np.dot(centre - p, n) * n
    return c, n, 1.6 * size


def _sphere_colour(s: Mapping[str, Any], loaded: set[int]) -> str:
    if s.get("fixed"):
        return "grey"
    return "orange" if s["id"] in loaded else "tan"


# --- pyvista (child process) ----------------------------------------------------------------
def _render_pyvista(scenario: Mapping[str, Any], path: Path) -> None:
    import pyvista as pv

    try:  # silence VTK's "bad X server connection" on a display-less machine
        from vtkmodules.vtkCommonCore import vtkLogger

        vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)
    except Exception:  # noqa: BLE001 - cosmetic only
        pass
    pv.OFF_SCREEN = True
    centre, size = _extent(scenario)
    loaded = {ld["sphere_id"] for ld in scenario.get("loads") or []}
    p = pv.Plotter(off_screen=True, window_size=SIZE)
    p.set_background("white")
    for s in scenario["spheres"]:
        p.add_mesh(pv.Sphere(radius=s["radius_m"], center=s["position_m"], theta_resolution=40,
                             phi_resolution=40), color=_sphere_colour(s, loaded),
                   smooth_shading=True)
        v = np.asarray(s.get("velocity_m_s") or (0, 0, 0), float)
        if np.linalg.norm(v) > 0:
            p.add_mesh(pv.Arrow(start=s["position_m"], direction=v / np.linalg.norm(v),
                                scale=2.2 * s["radius_m"]), color="tab:blue")
    for w in scenario.get("walls") or []:
        c, n, extent = _wall_patch(w, centre, size)
        p.add_mesh(pv.Plane(center=c, direction=n, i_size=extent, j_size=extent),
                   color="lightsteelblue", opacity=0.7, show_edges=True)
    byid = {s["id"]: s for s in scenario["spheres"]}
    for b in scenario.get("bonds") or []:
        a, c = np.asarray(byid[b["i"]]["position_m"]), np.asarray(byid[b["j"]]["position_m"])
        p.add_mesh(pv.Line(a, c).tube(radius=0.25 * min(byid[b["i"]]["radius_m"],
                                                        byid[b["j"]]["radius_m"])),
                   color="firebrick")
    g = np.asarray(scenario.get("gravity_m_s2") or (0, 0, 0), float)
    if np.linalg.norm(g) > 0:
        top = centre + size * np.array([-0.75, -0.75, 0.6])
        p.add_mesh(pv.Arrow(start=top, direction=g / np.linalg.norm(g), scale=0.3 * size),
                   color="black")
    p.view_isometric()
    p.reset_camera()
    p.screenshot(str(path))
    p.close()


def _child_main(argv: list[str]) -> int:
    spec = json.loads(Path(argv[0]).read_text())
    out = Path(argv[1])
    status = {}
    for key, scenario in spec.items():
        try:
            _render_pyvista(_decode(scenario), out / f"{key}.png")
            status[key] = "ok"
        except Exception as exc:  # noqa: BLE001 - reported back to the parent
            status[key] = f"{type(exc).__name__}: {exc}"
    (out / "status.json").write_text(json.dumps(status))
    return 0


def _decode(obj):
    return strict_json.decode(obj)


def _encode(obj):
    return strict_json.encode(obj, infinity="string")

def render_matplotlib(scenario: Mapping[str, Any]) -> bytes:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(SIZE[0] / 100, SIZE[1] / 100))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    centre, size = _extent(scenario)
    loaded = {ld["sphere_id"] for ld in scenario.get("loads") or []}
    u, v = np.mgrid[0:2 * np.pi:24j, 0:np.pi:12j]
    for s in scenario["spheres"]:
        x0, r = np.asarray(s["position_m"], float), float(s["radius_m"])
        ax.plot_surface(x0[0] + r * np.cos(u) * np.sin(v), x0[1] + r * np.sin(u) * np.sin(v),
                        x0[2] + r * np.cos(v), color=_sphere_colour(s, loaded), linewidth=0)
    for w in scenario.get("walls") or []:
        c, n, extent = _wall_patch(w, centre, size)
        a = np.cross(n, [1, 0, 0] if abs(n[0]) < 0.9 else [0, 1, 0])
        a /= np.linalg.norm(a)
        b = np.cross(n, a)
        s_, t_ = np.meshgrid([-0.5, 0.5], [-0.5, 0.5])
        pts = c[:, None, None] + extent * (a[:, None, None] * s_ + b[:, None, None] * t_)
        ax.plot_surface(pts[0], pts[1], pts[2], color="lightsteelblue", alpha=0.5)
    byid = {s["id"]: s for s in scenario["spheres"]}
    for bd in scenario.get("bonds") or []:
        a, c = np.asarray(byid[bd["i"]]["position_m"]), np.asarray(byid[bd["j"]]["position_m"])
        ax.plot(*zip(a, c, strict=True), color="firebrick", lw=2)
    half = 0.8 * size
    ax.set(xlim=(centre[0] - half, centre[0] + half), ylim=(centre[1] - half, centre[1] + half),
           zlim=(centre[2] - half, centre[2] + half), xlabel="x [m]", ylabel="y [m]",
           zlabel="z [m]")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return buf.getvalue()


# --- public -------------------------------------------------------------------------------
def render_scenes(scenarios: Mapping[str, Mapping[str, Any]], *, use_pyvista: bool = True
                  ) -> dict[str, tuple[str, str]]:
    """key -> (PNG data URI, how it was drawn: "pyvista" or "matplotlib (<why>)")."""
    out: dict[str, tuple[str, str]] = {}
    why = "pyvista disabled"
    pngs: dict[str, bytes] = {}
    if scenarios and use_pyvista:
        why = _pyvista_available()
        if not why:
            with tempfile.TemporaryDirectory(prefix="wb-scene-") as tmp:
                tmp = Path(tmp)
                (tmp / "in.json").write_text(json.dumps(
                    {k: _encode(dict(v)) for k, v in scenarios.items()}))
                env = dict(os.environ)
                root = str(Path(__file__).resolve().parent.parent)
                env["PYTHONPATH"] = os.pathsep.join(
                    [root] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
                try:
                    proc = subprocess.run(
                        [sys.executable, "-m", "comparisons.scene3d", str(tmp / "in.json"),
                         str(tmp)], env=env, stdin=subprocess.DEVNULL, capture_output=True,
                        timeout=TIMEOUT_S, check=False)
                    status = json.loads((tmp / "status.json").read_text())
                except (subprocess.TimeoutExpired, OSError, ValueError) as exc:
                    status = {}
                    why = f"pyvista renderer failed: {type(exc).__name__}"
                else:
                    if proc.returncode != 0:
                        why = f"pyvista renderer exited {proc.returncode}"
                for key, st in status.items():
                    png = tmp / f"{key}.png"
                    if st == "ok" and png.exists() and png.stat().st_size > 0:
                        pngs[key] = png.read_bytes()
                    else:
                        why = f"pyvista could not render off-screen: {st}"
    for key, scenario in scenarios.items():
        if key in pngs:
            out[key] = (_uri(pngs[key]), "pyvista (off-screen)")
        else:
            out[key] = (_uri(render_matplotlib(scenario)), f"matplotlib 3D ({why})")
    return out


def _pyvista_available() -> str:
    try:
        import importlib.util

        if importlib.util.find_spec("pyvista") is None:
            return "pyvista is not installed"
    except (ImportError, ValueError):
        return "pyvista is not installed"
    return ""


def _uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


if __name__ == "__main__":
    sys.exit(_child_main(sys.argv[1:]))
