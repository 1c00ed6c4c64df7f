"""Offscreen rendering to MP4, and the scripted-push videos of the mechanism presets.

``python -m pliant.sim.render PRESET OUT.mp4`` pushes a preset open with a scripted force at its
handle (along the true path tangent, above the break-away force) and records it.

Rendering needs an OpenGL backend without a display: EGL (Debian ``libegl1 libgl1
libegl-mesa0``) or OSMesa (``libosmesa6``, with ``MUJOCO_GL=osmesa``). When none is present,
:class:`RenderingUnavailableError` says so in one line.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import mujoco
import numpy as np

from pliant import files
from pliant.errors import PliantError
from pliant.sim.mechanisms import (
    PRESETS,
    LatchController,
    Mechanism,
    MechanismNames,
    Prismatic,
    add_mechanism,
    mechanism_state,
)
from pliant.sim.world import World


class RenderingUnavailableError(PliantError):
    """No offscreen OpenGL backend could be started."""


class ViewerUnavailableError(PliantError):
    """The interactive viewer cannot open (no display, or GLFW failed)."""


CAMERA_DISTANCE_M = 2.5
CAMERA_AZIMUTH_DEG = 35.0  # from behind the robot, this far to its side
CAMERA_ELEVATION_DEG = -20.0


def trial_camera(world: World) -> mujoco.MjvCamera:
    """A free camera behind the robot, to its side, looking between the base and the handle.

    For a door the camera takes the side away from the hinge, where the open leaf does not
    hide the robot; for a drawer the side of the (right) arm.
    """
    handle = world.truth().mechanism.p_world_handle
    base, yaw = world.q_start[:2], float(world.q_start[2])
    left = np.array([-math.sin(yaw), math.cos(yaw)])
    side = -1.0  # camera on the robot's right
    mechanism = world.mechanism
    if not isinstance(mechanism, Prismatic):
        side = 1.0 if float(left @ (handle[:2] - mechanism.hinge_point_m[:2])) > 0.0 else -1.0
    camera = mujoco.MjvCamera()
    camera.lookat[:] = np.r_[(base + handle[:2]) / 2.0, 0.8 * handle[2]]
    camera.distance = CAMERA_DISTANCE_M
    camera.azimuth = math.degrees(yaw) - side * CAMERA_AZIMUTH_DEG
    camera.elevation = CAMERA_ELEVATION_DEG
    return camera


def launch_viewer(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """MuJoCo's interactive viewer on ``model``/``data`` (blocks until it is closed)."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise ViewerUnavailableError(
            "no display: the MuJoCo viewer needs a graphical session (DISPLAY is not set)"
        )
    import mujoco.viewer  # GLFW only when needed

    try:
        mujoco.viewer.launch(model, data)
    except Exception as error:  # GLFW and GL report failures with various types
        raise ViewerUnavailableError(f"cannot open the MuJoCo viewer: {error}") from None


class VideoRecorder:
    """Frames of one MuJoCo model, written to an MP4 when closed.

    Args:
        model: the model to render (its ``<visual>`` settings apply).
        path: output file; written atomically (a temporary file renamed at :meth:`close`).
        fps: frames per second of the video.
        width, height: frame size in pixels.
        camera: a free camera (MjvCamera) or the name of a model camera; None for the default.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        path: str | os.PathLike[str],
        fps: int = 30,
        width: int = 640,
        height: int = 480,
        camera: mujoco.MjvCamera | str | None = None,
    ) -> None:
        import imageio.v2 as imageio  # the ffmpeg plugin is part of the sim extra

        self.path = Path(path)
        self.fps = fps
        self.camera = camera
        try:
            self._renderer = mujoco.Renderer(model, height, width)
        except Exception as error:  # the GL backends raise several unrelated types
            backend = os.environ.get("MUJOCO_GL", "default")
            raise RenderingUnavailableError(
                f"offscreen rendering with MUJOCO_GL={backend} failed ({error}); install EGL "
                "(Debian: libegl1 libgl1 libegl-mesa0) or OSMesa (libosmesa6, MUJOCO_GL=osmesa)"
            ) from None
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._partial = files.temporary_sibling(self.path, ".tmp.mp4")
        self._writer = imageio.get_writer(self._partial, fps=fps, macro_block_size=8)

    def capture(self, data: mujoco.MjData) -> None:
        """Render the current state of ``data`` as the next frame."""
        if self.camera is None:
            self._renderer.update_scene(data)
        else:
            self._renderer.update_scene(data, camera=self.camera)
        self._writer.append_data(self._renderer.render())

    def close(self) -> Path:
        """Finish the file and free the renderer; returns the video's path."""
        self._writer.close()
        self._renderer.close()
        self._partial.replace(self.path)
        return self.path

    def abort(self) -> None:
        """Free the writer and the renderer and delete the unfinished file."""
        try:
            self._writer.close()
        finally:
            self._renderer.close()
            self._partial.unlink(missing_ok=True)


def _push_scene(mech: Mechanism) -> tuple[mujoco.MjModel, MechanismNames]:
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.001
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.visual.quality.shadowsize = 1024
    spec.worldbody.add_light(
        pos=[0.0, 0.0, 3.0], dir=[0.0, 0.0, -1.0], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )
    spec.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3.0, 3.0, 0.05], rgba=[0.3, 0.35, 0.4, 1.0]
    )
    names = add_mechanism(spec, mech)
    return spec.compile(), names


def push_open_video(
    mech: Mechanism,
    path: str | os.PathLike[str],
    seconds: float = 5.0,
    fps: int = 30,
    push_n: float | None = None,
) -> Path:
    """Record ``mech`` pushed open at its handle by a scripted force.

    The force acts at the handle along the true tangent of its path; its magnitude is
    ``push_n`` or, by default, 1.3 × the break-away force (at least 8 N). It stops when the
    mechanism reaches 90 % of its range.
    """
    model, names = _push_scene(mech)
    data = mujoco.MjData(model)
    latch = LatchController(model, mech, names)
    joint = model.joint(names.joint)
    q_goal = 0.9 * float(joint.range[1])
    magnitude = push_n if push_n is not None else max(8.0, 1.3 * mech.latch.breakaway_force_n)
    body = model.body(names.moving_body).id
    camera = mujoco.MjvCamera()
    mujoco.mj_forward(model, data)
    handle = data.site_xpos[model.site(names.handle_site).id].copy()
    camera.lookat[:] = handle - np.array([0.25, 0.0, 0.15])
    camera.distance, camera.azimuth, camera.elevation = 2.4, 30.0, -20.0  # from the front-right
    recorder = VideoRecorder(model, path, fps=fps, camera=camera)
    steps_per_frame = round(1.0 / (fps * model.opt.timestep))
    try:
        for step in range(round(seconds / model.opt.timestep)):
            state = mechanism_state(model, data, names)
            force = magnitude * state.t_world_handle if state.q < q_goal else np.zeros(3)
            data.qfrc_applied[:] = 0.0
            mujoco.mj_applyFT(
                model, data, force, np.zeros(3), state.p_world_handle, body, data.qfrc_applied
            )
            latch.update(model, data)
            mujoco.mj_step(model, data)
            if step % steps_per_frame == 0:
                recorder.capture(data)
    except BaseException:
        recorder.abort()
        raise
    return recorder.close()


def main(argv: list[str] | None = None) -> int:
    """``python -m pliant.sim.render PRESET OUT.mp4``; exit code 2 on bad arguments."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2 or args[0] not in PRESETS:
        print(
            f"usage: python -m pliant.sim.render {{{','.join(PRESETS)}}} OUT.mp4", file=sys.stderr
        )
        return 2
    try:
        out = push_open_video(PRESETS[args[0]](), args[1])
    except RenderingUnavailableError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    print(f"wrote {out} ({math.ceil(out.stat().st_size / 1024)} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
