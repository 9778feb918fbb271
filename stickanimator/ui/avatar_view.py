"""The avatar viewport: the skinned avatar, lit, on a ground grid, following the playhead.

OpenGL 3.3 core profile through PyOpenGL (works on Mesa llvmpipe). The view is a QOpenGLWindow
in a window container rather than a QOpenGLWidget: a QOpenGLWidget makes Qt compose the whole
main window through GL on every repaint of any widget, which costs about 17 ms per repaint on a
software renderer; a native child window repaints on its own. Skinning runs in the vertex
shader: the document hands over the joints' world matrices for a frame (it caches them), this
view multiplies them by each mesh's inverse bind matrices when the frame changes, and paintGL
only uploads and draws. PyOpenGL is imported when the first GL context exists, so the window
opens before it loads. The scene and its drawing live in `AvatarRenderer`, which any GL target
drives: this window, and the offscreen framebuffer of `stickanimator render` (ui/render.py).
"""

from __future__ import annotations

import ctypes
import logging
from typing import TYPE_CHECKING, Any

import numpy as np
from PySide6.QtCore import QEvent, QPointF, Qt, Signal
from PySide6.QtGui import QSurfaceFormat
from PySide6.QtOpenGL import QOpenGLWindow
from PySide6.QtWidgets import QWidget

from ..resources import resource_path

if TYPE_CHECKING:
    from ..core.mapping import Mapping
    from ..core.retarget import AvatarMotion
    from ..core.skeleton import Avatar
    from ..document.change import Change
    from ..document.document import ProjectDocument
    from .state import EditorState

log = logging.getLogger(__name__)

GL: Any = None  # the OpenGL.GL module, imported in initializeGL

#: skeleton overlay colours per role (RGBA 0..1): the limb a chain follows
ROLE_COLOURS = {
    "torso": (0.15, 0.15, 0.15, 1.0),
    "head": (0.45, 0.2, 0.6, 1.0),
    "left_arm": (0.9, 0.35, 0.1, 1.0),
    "right_arm": (0.95, 0.75, 0.1, 1.0),
    "left_leg": (0.15, 0.45, 0.9, 1.0),
    "right_leg": (0.1, 0.7, 0.55, 1.0),
}
UNMAPPED = (0.6, 0.6, 0.6, 1.0)
MAX_INFLUENCES = 4


def surface_format() -> QSurfaceFormat:
    """The context every GL view of the app asks for: 3.3 core with a depth buffer."""
    fmt = QSurfaceFormat()
    fmt.setRenderableType(QSurfaceFormat.RenderableType.OpenGL)
    fmt.setVersion(3, 3)
    fmt.setProfile(QSurfaceFormat.OpenGLContextProfile.CoreProfile)
    fmt.setDepthBufferSize(24)
    # no multisampling: on a software renderer (Mesa llvmpipe) 4x MSAA doubles a frame's cost
    fmt.setSamples(0)
    # Qt paces repaints itself (QWindow.requestUpdate); waiting for a vertical blank in the
    # swap as well halves the rate whenever a frame takes a little over one refresh
    fmt.setSwapInterval(0)
    return fmt


# -- camera math (4x4, row-major, column vectors) -------------------------------------------
def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / np.tan(np.radians(fov_y_deg) / 2)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = f / aspect, f
    m[2, 2], m[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def look_at(eye: np.ndarray, target: np.ndarray, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    forward = target - eye
    forward = forward / np.linalg.norm(forward)
    side = np.cross(forward, up)
    side = side / np.linalg.norm(side)
    true_up = np.cross(side, forward)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = side, true_up, -forward
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def four_influences(joints: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(V, 4) joints and weights from (V, K): the K strongest four, renormalised, or padded
    with zero weights."""
    joints = np.asarray(joints)
    weights = np.asarray(weights, dtype=float)
    if joints.shape[1] > MAX_INFLUENCES:
        order = np.argsort(-weights, axis=1)[:, :MAX_INFLUENCES]
        joints = np.take_along_axis(joints, order, axis=1)
        weights = np.take_along_axis(weights, order, axis=1)
    pad = MAX_INFLUENCES - joints.shape[1]
    if pad > 0:
        joints = np.pad(joints, ((0, 0), (0, pad)))
        weights = np.pad(weights, ((0, 0), (0, pad)))
    total = weights.sum(axis=1, keepdims=True)
    weights = np.where(total > 0, weights / np.where(total > 0, total, 1), weights)
    return joints.astype(np.float32), weights.astype(np.float32)


def role_of_joints(mapping: Mapping | None, n_joints: int) -> list[str | None]:
    """For each joint, the role (torso, left_arm, ...) whose chain holds it."""
    roles: list[str | None] = [None] * n_joints
    if mapping is None:
        return roles
    for role, joints in mapping.chains().items():
        for j in joints:
            if 0 <= j < n_joints:
                roles[j] = role
    return roles


class _MeshBuffers:
    """One mesh's vertex array on the GPU."""

    def __init__(self, mesh) -> None:
        joints, weights = four_influences(mesh.joints, mesh.weights)
        self.inverse_bind = np.asarray(mesh.inverse_bind, dtype=float)
        self.color = np.asarray(mesh.base_color, dtype=np.float32)
        self.count = int(np.asarray(mesh.indices).size)
        n_vertices = len(mesh.positions)
        uvs = mesh.uvs if mesh.uvs is not None else np.zeros((n_vertices, 2))
        self.texture = _upload_texture(mesh.texture) if mesh.uvs is not None else None
        self.vao = GL.glGenVertexArrays(1)
        GL.glBindVertexArray(self.vao)
        self.vbos = []
        for location, data in enumerate(
            (
                np.asarray(mesh.positions, np.float32),
                np.asarray(mesh.normals, np.float32),
                joints,
                weights,
                np.asarray(uvs, np.float32),
            )
        ):
            vbo = GL.glGenBuffers(1)
            GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
            data = np.ascontiguousarray(data)
            GL.glBufferData(GL.GL_ARRAY_BUFFER, data.nbytes, data, GL.GL_STATIC_DRAW)
            GL.glEnableVertexAttribArray(location)
            GL.glVertexAttribPointer(location, data.shape[1], GL.GL_FLOAT, False, 0, None)
            self.vbos.append(vbo)
        self.ebo = GL.glGenBuffers(1)
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, self.ebo)
        indices = np.ascontiguousarray(np.asarray(mesh.indices, np.uint32))
        GL.glBufferData(GL.GL_ELEMENT_ARRAY_BUFFER, indices.nbytes, indices, GL.GL_STATIC_DRAW)
        GL.glBindVertexArray(0)

    def delete(self) -> None:
        if self.texture is not None:
            GL.glDeleteTextures(1, [self.texture])
        GL.glDeleteBuffers(len(self.vbos), self.vbos)
        GL.glDeleteBuffers(1, [self.ebo])
        GL.glDeleteVertexArrays(1, [self.vao])


def _upload_texture(image) -> int | None:
    """A mip-mapped RGBA texture from an (H, W, 4) uint8 image (glTF's uv origin is the
    image's first row, which is where GL starts reading too), or None without an image."""
    if image is None:
        return None
    pixels = np.ascontiguousarray(np.asarray(image, dtype=np.uint8))
    if pixels.ndim != 3 or pixels.shape[2] != 4:
        return None
    texture = GL.glGenTextures(1)
    GL.glBindTexture(GL.GL_TEXTURE_2D, texture)
    GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)
    h, w = pixels.shape[:2]
    GL.glTexImage2D(
        GL.GL_TEXTURE_2D, 0, GL.GL_RGBA8, w, h, 0, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE, pixels
    )
    GL.glGenerateMipmap(GL.GL_TEXTURE_2D)
    GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER, GL.GL_LINEAR_MIPMAP_LINEAR)
    GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAG_FILTER, GL.GL_LINEAR)
    GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
    return texture


class _LineBuffer:
    """A dynamic buffer of coloured vertices (position 3 + colour 4 floats)."""

    def __init__(self) -> None:
        self.vao = GL.glGenVertexArrays(1)
        self.vbo = GL.glGenBuffers(1)
        self.count = 0
        GL.glBindVertexArray(self.vao)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.vbo)
        stride = 7 * 4
        GL.glEnableVertexAttribArray(0)
        GL.glVertexAttribPointer(0, 3, GL.GL_FLOAT, False, stride, None)
        GL.glEnableVertexAttribArray(1)
        GL.glVertexAttribPointer(1, 4, GL.GL_FLOAT, False, stride, ctypes.c_void_p(12))
        GL.glBindVertexArray(0)

    def set(self, positions: np.ndarray, colours: np.ndarray) -> None:
        data = np.ascontiguousarray(np.hstack([positions, colours]).astype(np.float32))
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.vbo)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, data.nbytes, data, GL.GL_DYNAMIC_DRAW)
        self.count = len(data)

    def draw(self, mode) -> None:
        if self.count:
            GL.glBindVertexArray(self.vao)
            GL.glDrawArrays(mode, 0, self.count)

    def delete(self) -> None:
        GL.glDeleteBuffers(1, [self.vbo])
        GL.glDeleteVertexArrays(1, [self.vao])


def _compile(vertex: str, fragment: str):
    from OpenGL.GL import shaders

    return shaders.compileProgram(
        shaders.compileShader(vertex, GL.GL_VERTEX_SHADER),
        shaders.compileShader(fragment, GL.GL_FRAGMENT_SHADER),
        validate=False,  # validation needs a bound VAO in core profile; Mesa refuses without
    )


def _shader_source(name: str, defines: dict | None = None) -> str:
    text = resource_path("shaders", name).read_text(encoding="utf-8")
    if defines:
        head, _, rest = text.partition("\n")  # keep #version first
        extra = "".join(f"#define {k} {v}\n" for k, v in defines.items())
        text = f"{head}\n{extra}{rest}"
    return text


#: At most this many frames are solved to find the animation's extent (evenly spaced, and
#: every key), so a 10-minute project frames its camera in a moment.
EXTENT_FRAMES = 240


def animation_joints(doc: ProjectDocument) -> np.ndarray | None:
    """(N, 3) the avatar's joint positions over the animation (the keys and evenly spaced
    frames), for the camera to frame; None without an avatar."""
    session = doc.avatar_session
    count = doc.frame_count
    step = max(1, -(-count // EXTENT_FRAMES))
    motion = session.motion(slice(0, count, step))
    if motion is None:
        return None
    positions = [np.asarray(motion.world_matrices)[:, :, :3, 3].reshape(-1, 3)]
    for frame in doc.key_frames():
        if frame % step:
            at = session.motion_at(frame)
            if at is not None:
                positions.append(np.asarray(at.world_matrices)[:, :, :3, 3].reshape(-1, 3))
    return np.concatenate(positions)


def joint_world(motion: AvatarMotion) -> np.ndarray:
    """(J, 4, 4) world matrices of the avatar's joints from an `AvatarMotion` of one frame."""
    return np.asarray(motion.world_matrices[0])


class AvatarRenderer:
    """The avatar scene (avatar, pose, camera, overlay switch) and its GL drawing, for any
    GL target: the interactive `AvatarView` and the command line's offscreen render
    (ui/render.py) both draw through it, so a rendered PNG looks like the viewport. The GL
    methods run with the target's context current."""

    def __init__(self) -> None:
        self.avatar: Avatar | None = None
        self._avatar_dirty = True
        self._meshes: list[_MeshBuffers] = []
        self._skin: list[np.ndarray] = []  # per mesh (J, 4, 4) float32, for the current frame
        self.joint_positions = np.zeros((0, 3))
        self.roles: list[str | None] = []
        self.show_skeleton = False
        self.bounds = (np.array([0.0, 0.9, 0.0]), 1.8)  # centre, height
        self._skin_margin = (np.zeros(3), np.zeros(3))
        self._grid_dirty = True
        self.yaw, self.pitch, self.distance = 0.0, 8.0, 1.0
        self.target = np.zeros(3)
        self._line_program = None
        self._mesh_program = None
        self._grid: _LineBuffer | None = None
        self._bones: _LineBuffer | None = None
        self.front_view()

    # -- scene -----------------------------------------------------------------------------
    def set_avatar(self, avatar: Avatar | None, mapping: Mapping | None) -> None:
        """Show `avatar` (a `core.skeleton.Avatar`, or None for nothing) with its role
        mapping (for the overlay's colours), from the front; its pose comes with
        `set_world`."""
        self.avatar = avatar
        self._avatar_dirty = True
        self._skin, self.joint_positions = [], np.zeros((0, 3))
        if avatar is None:
            return
        skeleton = avatar.skeleton
        rest = skeleton.rest_world_positions()
        joints_lo, joints_hi = rest.min(axis=0), rest.max(axis=0)
        lo, hi = joints_lo.copy(), joints_hi.copy()
        for mesh in avatar.meshes:
            if len(mesh.positions):
                lo = np.minimum(lo, np.min(mesh.positions, axis=0))
                hi = np.maximum(hi, np.max(mesh.positions, axis=0))
        # how far the skin reaches past the joints at rest, kept around a moving skeleton
        self._skin_margin = (joints_lo - lo, hi - joints_hi)
        self._set_bounds(lo, hi)
        self.roles = role_of_joints(mapping, skeleton.n_joints)
        self.front_view()

    def _set_bounds(self, lo: np.ndarray, hi: np.ndarray) -> None:
        height = float(max(hi[1] - lo[1], np.linalg.norm(hi - lo) * 0.5, 1e-3))
        self.bounds = ((lo + hi) / 2, height)
        self._grid_dirty = True

    def frame_positions(self, joints: np.ndarray) -> None:
        """Frame the camera on joint positions (N, 3) gathered over the animation (raised
        hands, a jump, a walk across the floor), with the skin's margin around them, and
        look from the front."""
        joints = np.asarray(joints, dtype=float).reshape(-1, 3)
        joints = joints[np.all(np.isfinite(joints), axis=1)]
        if self.avatar is None or not len(joints):
            return
        below, above = self._skin_margin
        self._set_bounds(joints.min(axis=0) - below, joints.max(axis=0) + above)
        self.front_view()

    def set_world(self, world: np.ndarray) -> None:
        """Pose the avatar: (J, 4, 4) world matrices of its joints."""
        self.joint_positions = world[:, :3, 3].copy()
        meshes = self.avatar.meshes if self.avatar is not None else []
        self._skin = [
            np.ascontiguousarray((world @ mesh.inverse_bind).astype(np.float32)) for mesh in meshes
        ]

    # -- camera ----------------------------------------------------------------------------
    def front_view(self) -> None:
        centre, height = self.bounds
        self.target = np.asarray(centre, dtype=float).copy()
        self.yaw, self.pitch = 0.0, 8.0
        self.distance = 2.4 * height

    def eye(self) -> np.ndarray:
        yaw, pitch = np.radians(self.yaw), np.radians(self.pitch)
        direction = np.array(
            [np.sin(yaw) * np.cos(pitch), np.sin(pitch), np.cos(yaw) * np.cos(pitch)]
        )
        return self.target + self.distance * direction

    def matrices(self, aspect: float) -> tuple[np.ndarray, np.ndarray]:
        """(view, projection) 4x4 for a target `aspect` = width / height."""
        height = self.bounds[1]
        projection = perspective(35.0, aspect, 0.02 * height, 60.0 * height)
        return look_at(self.eye(), self.target), projection

    # -- GL --------------------------------------------------------------------------------
    def initialize_gl(self) -> None:
        """Import PyOpenGL and build the programs and buffers that do not depend on the
        avatar. Raises when OpenGL 3.3 core is not there."""
        global GL
        from OpenGL import GL as gl_module

        GL = gl_module
        self._line_program = _compile(_shader_source("line.vert"), _shader_source("line.frag"))
        self._mesh_program = None
        self._grid = _LineBuffer()
        self._bones = _LineBuffer()
        self._avatar_dirty = True

    def release_gl(self) -> None:
        """Delete this renderer's GL objects (before its context goes)."""
        for buffers in self._meshes:
            buffers.delete()
        self._meshes = []
        for buffer in (self._grid, self._bones):
            if buffer is not None:
                buffer.delete()
        self._grid = self._bones = None
        for program in (self._line_program, self._mesh_program):
            if program is not None:
                GL.glDeleteProgram(program)
        self._line_program = self._mesh_program = None
        self._avatar_dirty = True

    def paint(self, width: int, height: int, aspect: float) -> None:
        """Draw the scene into the bound framebuffer, `width` x `height` device pixels."""
        GL.glViewport(0, 0, width, height)
        GL.glClearColor(0.86, 0.88, 0.9, 1.0)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        if self.avatar is None:
            return
        if self._avatar_dirty:
            self._upload_avatar()
        if self._grid_dirty:
            self._upload_grid()
        self._draw(*self.matrices(aspect))

    def _upload_avatar(self) -> None:
        assert self.avatar is not None  # paint() draws nothing without one
        for buffers in self._meshes:
            buffers.delete()
        self._meshes = []
        if self._mesh_program is not None:
            GL.glDeleteProgram(self._mesh_program)
        n_joints = max(self.avatar.skeleton.n_joints, 1)
        self._mesh_program = _compile(
            _shader_source("mesh.vert", {"MAX_JOINTS": n_joints}), _shader_source("mesh.frag")
        )
        self._meshes = [_MeshBuffers(mesh) for mesh in self.avatar.meshes]
        self._upload_grid()
        self._avatar_dirty = False

    def _upload_grid(self) -> None:
        centre, height = self.bounds
        step = 10 ** np.floor(np.log10(height / 4))  # about 4 to 40 lines per avatar height
        half = np.ceil(1.5 * height / step) * step
        ticks = np.arange(-half, half + step / 2, step)
        ground = 0.0 if abs(centre[1]) < height else centre[1] - height / 2
        lines = []
        for t in ticks:
            lines += [
                [t + centre[0], ground, -half + centre[2]],
                [t + centre[0], ground, half + centre[2]],
            ]
            lines += [
                [-half + centre[0], ground, t + centre[2]],
                [half + centre[0], ground, t + centre[2]],
            ]
        positions = np.array(lines, dtype=float)
        colours = np.tile([0.55, 0.57, 0.6, 1.0], (len(positions), 1))
        axis = np.isclose(np.repeat(ticks, 4)[: len(positions)], 0.0)
        colours[axis] = [0.35, 0.37, 0.42, 1.0]
        assert self._grid is not None  # made in initialize_gl
        self._grid.set(positions, colours)
        self._grid_dirty = False

    def _draw(self, view: np.ndarray, projection: np.ndarray) -> None:
        assert self._grid is not None  # made in initialize_gl
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glEnable(GL.GL_BLEND)
        GL.glBlendFunc(GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA)
        GL.glUseProgram(self._line_program)
        self._set_camera(self._line_program, view, projection)
        self._grid.draw(GL.GL_LINES)

        program = self._mesh_program
        GL.glUseProgram(program)
        self._set_camera(program, view, projection)
        GL.glUniform3fv(GL.glGetUniformLocation(program, "u_eye"), 1, self.eye().astype(np.float32))
        joint_loc = GL.glGetUniformLocation(program, "u_joint")
        colour_loc = GL.glGetUniformLocation(program, "u_color")
        textured_loc = GL.glGetUniformLocation(program, "u_textured")
        GL.glUniform1i(GL.glGetUniformLocation(program, "u_texture"), 0)
        GL.glActiveTexture(GL.GL_TEXTURE0)
        for buffers, skin in zip(self._meshes, self._skin, strict=False):
            GL.glUniformMatrix4fv(joint_loc, len(skin), GL.GL_TRUE, skin)
            GL.glUniform4fv(colour_loc, 1, buffers.color)
            GL.glUniform1i(textured_loc, int(buffers.texture is not None))
            GL.glBindTexture(GL.GL_TEXTURE_2D, buffers.texture or 0)
            GL.glBindVertexArray(buffers.vao)
            GL.glDrawElements(GL.GL_TRIANGLES, buffers.count, GL.GL_UNSIGNED_INT, None)

        # an avatar without a mesh (a bare VRM skeleton) is shown by its bones
        if (self.show_skeleton or not self._meshes) and len(self.joint_positions):
            self._draw_skeleton(view, projection)
        GL.glBindVertexArray(0)

    def _draw_skeleton(self, view: np.ndarray, projection: np.ndarray) -> None:
        assert self.avatar is not None and self._bones is not None  # paint() checked
        parents = self.avatar.skeleton.parents
        children = np.flatnonzero(parents >= 0)
        colours = np.array(
            [ROLE_COLOURS.get(r, UNMAPPED) if r else UNMAPPED for r in self.roles] or [UNMAPPED]
        )
        segments = np.empty((2 * len(children), 3))
        segments[0::2] = self.joint_positions[parents[children]]
        segments[1::2] = self.joint_positions[children]
        seg_colours = np.repeat(colours[children], 2, axis=0) if len(children) else np.zeros((0, 4))
        GL.glDisable(GL.GL_DEPTH_TEST)  # the overlay shows through the skin
        GL.glEnable(GL.GL_PROGRAM_POINT_SIZE)
        GL.glUseProgram(self._line_program)
        self._set_camera(self._line_program, view, projection)
        self._bones.set(segments, seg_colours)
        self._bones.draw(GL.GL_LINES)
        GL.glUniform1f(GL.glGetUniformLocation(self._line_program, "u_point_size"), 7.0)
        self._bones.set(self.joint_positions, colours[: len(self.joint_positions)])
        self._bones.draw(GL.GL_POINTS)
        GL.glUniform1f(GL.glGetUniformLocation(self._line_program, "u_point_size"), 1.0)
        GL.glEnable(GL.GL_DEPTH_TEST)

    @staticmethod
    def _set_camera(program, view, projection) -> None:
        GL.glUniformMatrix4fv(
            GL.glGetUniformLocation(program, "u_view"), 1, GL.GL_TRUE, view.astype(np.float32)
        )
        GL.glUniformMatrix4fv(
            GL.glGetUniformLocation(program, "u_projection"),
            1,
            GL.GL_TRUE,
            projection.astype(np.float32),
        )


class AvatarView(QOpenGLWindow):
    """Orbit with the left button, pan with the middle button (or Shift+left), zoom with the
    wheel; `front_view()` resets the camera. `widget` is the container to put in a layout.
    The scene and its drawing are the `renderer`'s; this window feeds it the document's
    pose for the playhead and the mouse's camera moves."""

    #: a sentence for the status bar (GL trouble, for one)
    message = Signal(str)
    #: files dropped on the view (a native window: its drops do not reach the main window)
    filesDropped = Signal(list)

    def __init__(self, state: EditorState, parent: QWidget | None = None) -> None:
        super().__init__(QOpenGLWindow.UpdateBehavior.NoPartialUpdate)
        self.setFormat(surface_format())
        # keyboard focus stays with the widgets, so the window's shortcuts keep working
        self.setFlag(Qt.WindowType.WindowDoesNotAcceptFocus, True)
        self.widget = QWidget.createWindowContainer(self, parent)
        self.widget.setMinimumSize(240, 240)
        self.widget.setAccessibleName("Avatar view")
        self.widget.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self._state = state
        self._doc: ProjectDocument | None = None
        self._gl_ready = False
        self.renderer = AvatarRenderer()
        self._mouse: QPointF | None = None
        self.paint_count = 0
        self.gl_error: str | None = None
        state.frameChanged.connect(self._on_frame)

    # -- document --------------------------------------------------------------------------
    def set_document(self, doc: ProjectDocument) -> None:
        if self._doc is not None:
            self._doc.changed.disconnect(self._on_changed)
        self._doc = doc
        doc.changed.connect(self._on_changed)
        self._load_avatar()

    def _on_changed(self, change: Change) -> None:
        if change.avatar:
            self._load_avatar()
        elif change.poses_changed:
            self._update_pose()

    def _on_frame(self, _frame: int) -> None:
        self._update_pose()

    def _load_avatar(self) -> None:
        if self._doc is None:
            return
        session = self._doc.avatar_session
        self.renderer.set_avatar(session.avatar, session.mapping)
        self._frame_animation()
        self._update_pose()
        self.update()

    def _frame_animation(self) -> None:
        if self._doc is not None and self.renderer.avatar is not None:
            joints = animation_joints(self._doc)
            if joints is not None:
                self.renderer.frame_positions(joints)

    def show_motion(self, motion: AvatarMotion) -> None:
        """Show a pose the document does not hold yet (a drag preview); the next frame or
        document change shows the document's again."""
        if motion is not None and self.renderer.avatar is not None:
            self._set_world(joint_world(motion))

    def refresh_pose(self) -> None:
        self._update_pose()

    def _update_pose(self) -> None:
        if self._doc is None or self.renderer.avatar is None:
            return
        motion = self._doc.avatar_session.motion_at(self._state.frame)
        if motion is None:
            return
        self._set_world(joint_world(motion))

    def _set_world(self, world: np.ndarray) -> None:
        self.renderer.set_world(world)
        self.update()

    def event(self, event) -> bool:
        kind = event.type()
        if kind in (QEvent.Type.DragEnter, QEvent.Type.DragMove):
            if event.mimeData().hasUrls():
                event.acceptProposedAction()
                return True
        elif kind == QEvent.Type.Drop and event.mimeData().hasUrls():
            paths = [u.toLocalFile() for u in event.mimeData().urls() if u.isLocalFile()]
            event.acceptProposedAction()
            self.filesDropped.emit(paths)
            return True
        return super().event(event)

    # -- camera ----------------------------------------------------------------------------
    def front_view(self) -> None:
        """From the front, framing the whole animation as it is now."""
        self._frame_animation()
        self.renderer.front_view()
        self.update()

    def set_show_skeleton(self, on: bool) -> None:
        self.renderer.show_skeleton = bool(on)
        self.update()

    def _aspect(self) -> float:
        return max(self.width(), 1) / max(self.height(), 1)

    def mousePressEvent(self, event) -> None:  # noqa: N802
        self._mouse = event.position()

    def mouseMoveEvent(self, event) -> None:  # noqa: N802
        if self._mouse is None:
            return
        delta = event.position() - self._mouse
        self._mouse = event.position()
        pan = event.buttons() & Qt.MouseButton.MiddleButton or (
            event.buttons() & Qt.MouseButton.LeftButton
            and event.modifiers() & Qt.KeyboardModifier.ShiftModifier
        )
        camera = self.renderer
        if pan:
            view, _ = camera.matrices(self._aspect())
            scale = camera.distance / max(self.height(), 1) * 0.65
            camera.target -= view[0, :3] * delta.x() * scale
            camera.target += view[1, :3] * delta.y() * scale
        elif event.buttons() & Qt.MouseButton.LeftButton:
            camera.yaw -= delta.x() * 0.4
            camera.pitch = float(np.clip(camera.pitch + delta.y() * 0.3, -85, 85))
        self.update()

    def mouseReleaseEvent(self, event) -> None:  # noqa: N802
        self._mouse = None

    def wheelEvent(self, event) -> None:  # noqa: N802
        camera = self.renderer
        camera.distance *= 0.999 ** event.angleDelta().y()
        height = camera.bounds[1]
        camera.distance = float(np.clip(camera.distance, 0.2 * height, 20 * height))
        self.update()

    # -- GL --------------------------------------------------------------------------------
    def initializeGL(self) -> None:  # noqa: N802
        try:
            self.renderer.initialize_gl()
            self._gl_ready = True
        except Exception as exc:  # a broken driver must not take the editor down with it
            self.gl_error = f"The 3D view cannot start OpenGL 3.3: {exc}"
            log.exception("OpenGL initialisation failed")
            self.message.emit(self.gl_error)

    def paintGL(self) -> None:  # noqa: N802
        self.paint_count += 1
        if not self._gl_ready:
            return
        # the whole window, in device pixels (HiDPI screens)
        ratio = self.devicePixelRatio()
        try:
            self.renderer.paint(
                round(self.width() * ratio), round(self.height() * ratio), self._aspect()
            )
        except Exception as exc:
            self._gl_ready = False
            self.gl_error = f"The 3D view stopped drawing: {exc}"
            log.exception("OpenGL drawing failed")
            self.message.emit(self.gl_error)
