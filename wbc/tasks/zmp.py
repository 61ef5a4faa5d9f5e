"""ZMP task (Eq. 2 and 6): the zero moment point at a given point p of the ground.

Eq. 2 (with the paper's planar torque term, Eq. 3) is a ratio ``x_zmp = N / D``. With the
world z up and rotations about +y, for a ground at height ``h``::

    D = sum_i m_i (z̈_i + g)                       = m (c̈_z + g)
    N = sum_i m_i x_i (z̈_i + g) - sum_i m_i (z_i - h) ẍ_i - sum_i L̇_i,y
      = m g c_x - L̇_O,y

where ``L̇_O`` is the rate of angular momentum about the world point O = (0, 0, h) (the paper
writes ``+ τ_z`` because its rotation axis is z; about +y the sign flips). Both are linear in
q̈: ``c̈ = J_c q̈ + J̇_c q̇`` and ``L̇_G = A_G,ang q̈ + Ȧ_G,ang q̇`` (Pinocchio's centroidal map), and
``L̇_O,y = L̇_G,y + m ((c_z - h) c̈_x - c_x c̈_z)``. Instead of the ratio, the task is the
paper's Eq. 6 ("move the coordinate system to the desired ZMP"): ``N - p D = 0``, i.e. the
moment about p of gravity and inertial forces has no y component. The row is divided by
``m g`` so that it reads in metres. In stance with p = F this row is exactly
``-τ_α / (m g) = 0`` (no virtual toe torque). The same for the y axis with L̇_O,x.
"""

from __future__ import annotations

from ..checks import real
from ..exceptions import InvalidInput
from ..state import RobotState
from .base import Task, TaskRows


class ZmpTask(Task):
    """ZMP at the ground point ``point`` along the given axis ("x", or "y" for 3-D robots).

    Rows ``A q̈ = b`` of Eq. 6: ``(N - p D) / (m g) = 0`` (see the module docstring); the
    residual ``A q̈ - b`` equals ``(x_zmp - p) D / (m g)`` [m] (for axis x).

    Args:
        point: the desired ZMP coordinate along ``axis`` [m] (world).
        axis: "x" or "y".
        ground_height: height h of the ground [m].
    """

    engine_kind = "ZMP"
    engine_fields = ("_point", "_ground_height")

    def __init__(
        self,
        point: float = 0.0,
        axis: str = "x",
        ground_height: float = 0.0,
        name: str | None = None,
    ):
        if axis not in ("x", "y"):
            raise InvalidInput("axis", axis, "'x' or 'y'")
        self._axis = axis
        self.point = point
        self.ground_height = ground_height
        self.name = name or f"zmp_{axis}"
        self.dim = 1

    @property
    def axis(self) -> str:
        """The world axis (read-only: the rows and the compiled backend are built for it)."""
        return self._axis

    def rows(self, state: RobotState) -> TaskRows:
        """Return the ZMP row ``(N - p D) / (m g) = 0`` as ``A q̈ = b``, from the engine.

        With ``J_c = A_G,lin / m`` and ``J̇_c q̇ = (Ȧ_G q̇)_lin / m`` (the rate of linear momentum
        is ``m c̈``), the row is one weighted sum of the rows of the centroidal map ``A_G`` and
        ``b`` the same sum of the centroidal drift. For axis x::

            N - p D = m g (c_x - p) - L̇_G,y - m zc c̈_x + m (c_x - p) c̈_z
            A = (-A_G[4] - zc A_G[0] + (c_x - p) A_G[2]) / (m g)

        (the h c̈_x term of N cancels with the shift of L̇_O to height h); for axis y,
        ``N - p D = m g (c_y - p) + L̇_G,x - m zc c̈_y + m (c_y - p) c̈_z``. Computed by the
        engine (``wbc._core``'s ZMP rows, the controllers' own), at the state's ``(q, v)``.
        """
        from ..backends.rows import engine_rows

        return engine_rows(self, state)

    def set_point(self, point: float) -> None:
        """Move the desired ZMP to ``point`` [m]."""
        self.point = point

    @property
    def point(self) -> float:
        """The desired ZMP coordinate [m] (validated where it is set)."""
        return self._point

    @point.setter
    def point(self, value: float) -> None:
        self._point = real("point", value, "a finite coordinate [m]")

    @property
    def ground_height(self) -> float:
        """The ground's height [m]."""
        return self._ground_height

    @ground_height.setter
    def ground_height(self, value: float) -> None:
        self._ground_height = real("ground_height", value, "a finite coordinate [m]")
