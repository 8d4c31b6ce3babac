"""Degrees of freedom of a 2D vector basis addressed by boundary name."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from skfem import CellBasis

from pipeline.fe.elasticity import is_vector, vector_size

Displacement = Callable[[np.ndarray], np.ndarray]


def boundary_dofs(basis: CellBasis, names: str | Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """DOFs of named boundaries, split by displacement component.

    Parameters
    ----------
    basis : skfem.CellBasis
        2D ``ElementVector`` basis, or a scalar basis whose displacement DOFs are
        2 d + i (see :func:`pipeline.fe.elasticity.vector_element_dofs`), on a mesh
        with named ``boundaries``.
    names : str or sequence of str
        Boundary names (e.g. "bore", "cut_left").

    Returns
    -------
    ux_dofs, uy_dofs : ndarray of int, shape (n,)
        DOFs of the x and y components at the same nodes, sorted by node.
    """
    names = [names] if isinstance(names, str) else list(names)
    facets = np.unique(np.concatenate([basis.mesh.boundaries[n] for n in names]))
    view = basis.get_dofs(facets)
    if not is_vector(basis):
        d = np.sort(view.all())
        return 2 * d, 2 * d + 1
    ux, uy = view.all("u^1"), view.all("u^2")
    order = np.argsort(ux)
    return ux[order], uy[order]


def dof_coordinates(basis: CellBasis, dofs: np.ndarray) -> np.ndarray:
    """Coordinates (n, 2) [mm] of the nodes of displacement DOFs ``dofs``."""
    dofs = np.asarray(dofs)
    return (basis.doflocs[:, dofs] if is_vector(basis) else basis.doflocs[:, dofs // 2]).T


def component_indices(basis: CellBasis) -> tuple[np.ndarray, np.ndarray]:
    """All x DOFs and all y DOFs of the displacement (``split_indices`` of a vector basis)."""
    if is_vector(basis):
        return basis.split_indices()
    n = 2 * basis.N
    return np.arange(0, n, 2), np.arange(1, n, 2)


def prescribed_displacement(
    basis: CellBasis, names: str | Sequence[str], displacement: Displacement
) -> tuple[np.ndarray, np.ndarray]:
    """Dirichlet DOFs and values for a displacement field on named boundaries.

    Parameters
    ----------
    basis : skfem.CellBasis
        2D vector basis (P2: values are interpolated at vertices and mid-edge nodes).
    names : str or sequence of str
        Boundary names.
    displacement : callable
        Maps node coordinates of shape (n, 2) [mm] to displacements (n, 2) [mm].

    Returns
    -------
    dofs : ndarray of int, shape (2 n,)
        x DOFs followed by y DOFs.
    values : ndarray, shape (2 n,)
        Prescribed displacement of each DOF [mm].
    """
    ux, uy = boundary_dofs(basis, names)
    xy = dof_coordinates(basis, ux)
    u = np.asarray(displacement(xy), dtype=np.float64)
    if u.shape != xy.shape:
        raise ValueError(f"displacement returned shape {u.shape}, expected {xy.shape}")
    return np.concatenate([ux, uy]), np.concatenate([u[:, 0], u[:, 1]])


def rigid_body_modes(basis: CellBasis) -> np.ndarray:
    """The three in-plane rigid-body modes (x, y translation, rotation about the origin).

    Parameters
    ----------
    basis : skfem.CellBasis
        2D ``ElementVector`` basis.

    Returns
    -------
    ndarray, shape (N, 3)
        Columns u_x = 1; u_y = 1; (u_x, u_y) = (-y, x) [mm per rad].
    """
    ix, iy = component_indices(basis)
    x, y = dof_coordinates(basis, ix).T
    modes = np.zeros((vector_size(basis), 3))
    modes[ix, 0] = 1.0
    modes[iy, 1] = 1.0
    modes[ix, 2] = -y
    modes[iy, 2] = x
    return modes


def merge_dirichlet(*conditions: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Combine Dirichlet conditions, dropping repeated DOFs (e.g. at boundary corners).

    Parameters
    ----------
    *conditions : (dofs, values)
        DOF arrays (int) and prescribed values [mm] of the same length.

    Returns
    -------
    dofs, values : ndarray
        Unique DOFs (sorted) and their values.

    Raises
    ------
    ValueError
        If a DOF is prescribed twice with values differing by more than 1e-12 mm.
    """
    dofs = np.concatenate([np.asarray(d, dtype=np.int64) for d, _ in conditions])
    values = np.concatenate([np.asarray(v, dtype=np.float64) for _, v in conditions])
    uniq, first, inverse = np.unique(dofs, return_index=True, return_inverse=True)
    merged = values[first]
    if np.any(np.abs(values - merged[inverse]) > 1e-12):
        raise ValueError("a DOF is prescribed twice with different values")
    return uniq, merged
