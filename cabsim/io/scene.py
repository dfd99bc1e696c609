"""The viewing scene: the EP09 twin and the motion platform side by side, composed in code.

Composition with ``MjSpec.attach`` (MuJoCo model editing): ``models/ep09.xml`` at the origin under prefix
``ep09/``, ``models/hexapod.xml`` :data:`PLATFORM_OFFSET_Y` to its right under prefix ``hexapod/``, plus a
floor, a key light, a brighter headlight and a sky for viewing (the same look as ``models/scene_ep09.xml``
and ``models/scene_hexapod.xml``, which show one model each). Each model stays a single file that loads and
simulates alone, without a light: offscreen renders of a bare model come out almost black.

Why in code and not a ``models/scene.xml`` with ``<attach>``: the two models author different global
options (ep09: 0.5 ms step, Euler damping off; hexapod: 1 ms step, dense Jacobian). An XML attach then
either fails (``conflict="error"``) or prints an "Attach conflict" warning on every compile (and writes
``MUJOCO_LOG.TXT`` into the working directory). Here the scene's options are resolved explicitly before
attaching, so the scene compiles without a warning:

- time step: the finer of the two (0.5 ms); the hexapod's leg loop (5 Hz, critically damped) is
  unaffected by a finer step;
- disable flags: the union (contacts off in both; Euler damping off from ep09; the hexapod has no joint
  damping, so this does not change it);
- Jacobian: the hexapod's (dense); integrator and gravity must agree, else :class:`ValueError`.

The twin's custom numeric keeps its unprefixed name ``cabsim_creep``, the marker of the wheel-rail
passive-force callback (:mod:`cabsim.vehicle.creep`), so the ep09 part stands on its tracks and moves
exactly as ``ep09.xml`` alone.

The floor (plane at z = 0: the rail top of the twin's track frame and the platform's base joint plane)
has contype/conaffinity 0, so the two models stay uncoupled. Keyframes come from the models
(``ep09/home``, ``hexapod/neutral``).

Use: ``python -m cabsim.io.scene --view`` (viewer), ``--write scene.xml`` (the composed MJCF, for
``python -m mujoco.viewer --mjcf=scene.xml``).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np

from cabsim.paths import MODELS_DIR
from cabsim.vehicle import creep

# [m] lateral distance of the platform centre from the track centre line: half the published EP09 width
# (2.974 m, Wikipedia "PKP class EP09") = 1.49 m + platform base radius 1.35 m (hexapod.xml base_slab)
# + 3 m walkway = 5.84 m, rounded to 6.0 m; the platform stands on the right (-y).
PLATFORM_OFFSET_Y = -6.0
FLOOR_HALF_SIZE = (30.0, 15.0)  # [m] floor plane half extents (x, y): the 16.7 m locomotive and the platform


def _resolve_options(specs: Sequence[mujoco.MjSpec]) -> dict[str, object]:
    """Options shared by the scene and every child (see the module docstring); ValueError on a clash."""
    first = specs[0].option
    for spec in specs[1:]:
        if spec.option.integrator != first.integrator:
            raise ValueError(f"scene: the models use different integrators ({first.integrator} vs "
                             f"{spec.option.integrator}); compose them by hand")
        if not np.allclose(spec.option.gravity, first.gravity):
            raise ValueError(f"scene: the models use different gravity ({first.gravity} vs "
                             f"{spec.option.gravity})")
    flags = 0
    for spec in specs:
        flags |= int(spec.option.disableflags)
    dense = [s.option.jacobian for s in specs if s.option.jacobian == mujoco.mjtJacobian.mjJAC_DENSE]
    return {
        "timestep": min(float(s.option.timestep) for s in specs),
        "disableflags": flags,
        "jacobian": dense[0] if dense else first.jacobian,
        "integrator": first.integrator,
        "gravity": np.array(first.gravity, dtype=float),
    }


def _add_lighting(scene: mujoco.MjSpec) -> None:
    """Key light, headlight and sky of the scene files (``models/scene_*.xml``), added to ``scene``."""
    scene.worldbody.add_light(name="key_light", pos=[0.0, -3.0, 12.0], dir=[0.0, 0.2, -1.0],
                              type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    headlight = scene.visual.headlight
    headlight.ambient, headlight.diffuse, headlight.specular = [0.3] * 3, [0.5] * 3, [0.0] * 3
    scene.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                      builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.3, 0.5, 0.7],
                      rgb2=[0.0, 0.0, 0.0], width=512, height=3072)


def build_scene(models_dir: Path = MODELS_DIR) -> mujoco.MjSpec:
    """Compose ep09.xml and hexapod.xml side by side with a floor, a light and a sky; return the spec.

    Raises
    ------
    FileNotFoundError
        If either model file is missing.
    ValueError
        If the models' integrators or gravity differ (no silent choice).
    """
    paths = {"ep09": models_dir / "ep09.xml", "hexapod": models_dir / "hexapod.xml"}
    for path in paths.values():
        if not path.is_file():
            raise FileNotFoundError(f"scene: model file {path} not found")
    children = {name: mujoco.MjSpec.from_file(str(path)) for name, path in paths.items()}
    scene = mujoco.MjSpec()
    scene.modelname = "scene"
    # the children's user sizes (ep09: creep inputs in userdata, wheelset joint roles in joint user)
    scene.nuserdata = max(child.nuserdata for child in children.values())
    scene.nuser_jnt = max(child.nuser_jnt for child in children.values())
    scene.compiler.degree = False  # angle="radian"
    scene.compiler.autolimits = True
    options = _resolve_options(list(children.values()))
    for spec in (scene, *children.values()):
        for key, value in options.items():
            setattr(spec.option, key, value)
    _add_lighting(scene)
    scene.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                             size=[*FLOOR_HALF_SIZE, 0.1], rgba=[0.22, 0.24, 0.27, 1.0],
                             contype=0, conaffinity=0)
    places = {"ep09": [0.0, 0.0, 0.0], "hexapod": [0.0, PLATFORM_OFFSET_Y, 0.0]}
    for name, child in children.items():
        frame = scene.worldbody.add_frame(name=f"{name}_place", pos=places[name])
        scene.attach(child, frame=frame, prefix=f"{name}/")
    # the twin's wheel-rail callback acts on a model whose numeric is named CREEP_NUMERIC (its marker) and
    # reads the contact and drive numerics by name: unprefixed, the ep09 part of the scene stands on its
    # rails and moves as ep09.xml alone
    for name in creep.CALLBACK_NUMERICS:
        scene.numeric(f"ep09/{name}").name = name
    return scene


def scene_model(models_dir: Path = MODELS_DIR) -> mujoco.MjModel:
    """Compile :func:`build_scene`."""
    return build_scene(models_dir).compile()


def write_scene_xml(path: str | Path, models_dir: Path = MODELS_DIR) -> Path:
    """Write the composed scene as one MJCF file (generated: regenerate after a model changes)."""
    spec = build_scene(models_dir)
    spec.compile()
    path = Path(path)
    path.write_text(spec.to_xml())
    return path


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m cabsim.io.scene``: open the scene in the MuJoCo viewer or write it as MJCF."""
    parser = argparse.ArgumentParser(prog="python -m cabsim.io.scene", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--write", metavar="FILE", help="write the composed scene as one MJCF file")
    parser.add_argument("--view", action="store_true", help="open the MuJoCo viewer on the scene")
    args = parser.parse_args(argv)
    if not args.write and not args.view:
        parser.print_help()
        return 2
    if args.write:
        print(f"scene written to {write_scene_xml(args.write)}")
    if args.view:
        import mujoco.viewer

        creep.install()  # the twin's wheel-rail forces (vertical contact on its tracks, creep)
        model = scene_model()
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key("ep09/home").id)
        mujoco.viewer.launch(model, data)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
