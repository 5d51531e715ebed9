"""Voronoi model against numbers computed with cellGPU (``shared/reference/cellgpu``).

N = 100 cells in a box of side 10, strips of two types, gamma0 = 0.2; a Poisson
("uniform") and a jittered-lattice configuration.  cellGPU's Voronoi forces act as
-grad(E_quad + 2 gamma0 L_het) (our ``tension_convention="cellgpu"``) while its energy is
E_quad + gamma0 L_het; see the folder's README.txt.  Skipped when ../shared is absent.
"""

import numpy as np
import pytest

from interfacelab.models.triangulation import build_periodic_delaunay, neighbour_sets
from interfacelab.models.voronoi import VoronoiForces, evaluate

CASES = ["uniform", "jittered"]


@pytest.fixture(params=CASES)
def ref(request, shared_dir):
    path = shared_dir / "reference" / "cellgpu" / f"voronoi_strips_N100_L10_{request.param}.npz"
    if not path.is_file():
        pytest.skip(f"{path} is not present")
    with np.load(path) as data:
        return request.param, {k: data[k] for k in data.files}


def _params(d):
    assert float(d["kP"]) == 1.0  # our energy has no perimeter stiffness
    return {"ka": float(d["kA"]), "a0": float(d["a0"]), "p0": float(d["p0"])}


def test_shapes_and_energies(ref):
    _, d = ref
    ev = evaluate(
        d["positions"], d["types"], float(d["box_L"]), gamma0=float(d["gamma0"]), **_params(d)
    )
    np.testing.assert_allclose(ev.areas, d["area"], rtol=0, atol=1e-10)
    np.testing.assert_allclose(ev.perimeters, d["perimeter"], rtol=0, atol=1e-10)
    assert ev.energy_quad == pytest.approx(float(d["E_quad"]), abs=1e-10)
    assert ev.line_length == pytest.approx(float(d["L_het"]), abs=1e-10)
    assert ev.energy == pytest.approx(float(d["E_single"]), abs=1e-10)
    assert ev.energy == pytest.approx(float(d["E_cellgpu_computeEnergy"]), abs=1e-10)
    assert ev.energy_double == pytest.approx(float(d["E_double"]), abs=1e-10)


def test_cellgpu_convention_forces(ref):
    _, d = ref
    ev = evaluate(
        d["positions"],
        d["types"],
        float(d["box_L"]),
        gamma0=float(d["gamma0"]),
        tension_convention="cellgpu",
        **_params(d),
    )
    assert ev.tension_convention == "cellgpu"
    np.testing.assert_allclose(ev.forces, d["forces_cellgpu"], rtol=0, atol=1e-8)


@pytest.mark.parametrize("convention", ["single", "cellgpu"])
def test_forces_without_tension(ref, convention):
    _, d = ref
    ev = evaluate(
        d["positions"], d["types"], float(d["box_L"]), tension_convention=convention, **_params(d)
    )
    np.testing.assert_allclose(ev.forces, d["forces_cellgpu_gamma0"], rtol=0, atol=1e-8)


def test_single_convention_forces(ref):
    # The file's single-convention forces are finite differences (their accuracy: ~3e-6
    # uniform, ~1e-8 jittered); cellGPU's differ from them by up to ~0.35.
    name, d = ref
    ev = evaluate(
        d["positions"], d["types"], float(d["box_L"]), gamma0=float(d["gamma0"]), **_params(d)
    )
    tol = 1e-5 if name == "uniform" else 1e-7
    np.testing.assert_allclose(ev.forces, d["forces_single_convention"], rtol=0, atol=tol)
    assert np.abs(ev.forces - d["forces_cellgpu"]).max() > 0.1
    # forces_cellgpu - forces_cellgpu_gamma0 = 2 gamma0 (-grad L_het)
    tension = ev.forces - d["forces_cellgpu_gamma0"]
    np.testing.assert_allclose(
        2 * tension, d["forces_cellgpu"] - d["forces_cellgpu_gamma0"], rtol=0, atol=1e-8
    )


def test_triangulation_and_vertices(ref, shared_dir):
    name, d = ref
    pos, box = d["positions"], float(d["box_L"])
    tri, nbr = build_periodic_delaunay(pos, box)
    ours = neighbour_sets(tri, len(pos))
    theirs = [set(row[row >= 0].tolist()) for row in d["delaunay_neighbors"]]
    assert ours == theirs
    # the Voronoi vertices are cellGPU's vertex-model vertices (CGAL circumcentres)
    path = shared_dir / "reference" / "cellgpu" / f"vertex_strips_N100_L10_{name}.npz"
    if not path.is_file():
        pytest.skip(f"{path} is not present")
    with np.load(path) as v:
        vertices = v["vertex_positions"]
    m = VoronoiForces(len(pos), d["types"], box)
    m.compute(pos, tri, nbr)
    h = m.voronoi_vertices()
    diff = h[:, None, :] - vertices[None, :, :]
    diff -= box * np.round(diff / box)
    dist = np.hypot(diff[..., 0], diff[..., 1])
    nearest = dist.argmin(axis=1)
    assert len(set(nearest.tolist())) == len(vertices) == len(h)
    assert dist.min(axis=1).max() < 1e-10
