"""The engine build's source changes (app/engine_edits.py) apply exactly, and only where meant."""
import numpy as np
import pytest

from app import engine
from app.bench.cloth_contact_bench import stacked_sheets
from app.engine import EngineBuildError, patch_source
from app.engine_edits import INTERNALS, PROJECTION, SOFT_BODY, SOFT_BODY_CPP, WORLD
from app.engine_edits_speed import CONJUGATE_RESIDUAL, MASS_SPRING


def _tree(tmp_path, originals=None, setup_line=engine.SETUP_VERSION):
    """A stand-in source tree: each file holds its originals between lines of its own."""
    originals = originals or {name: [old for old, _ in changes] for name, changes in engine.EDITS.items()}
    for name, texts in originals.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("// kept\n" + "\n// kept\n".join(texts) + "\n// kept\n")
    (tmp_path / "setup.py").write_text(f"setup(\n    name='pybullet',\n    {setup_line}\n)\n")


def test_the_patch_changes_what_it_names_and_labels_the_version(tmp_path):
    _tree(tmp_path)
    patch_source(tmp_path)
    for name, changes in engine.EDITS.items():
        text = (tmp_path / name).read_text()
        for old, new in changes:
            assert new in text and (old in new or old not in text)
        assert text.startswith("// kept\n") and text.count("// kept\n") == len(changes) + 1
    assert f"version='{engine.PATCHED_VERSION}'," in (tmp_path / "setup.py").read_text()
    # The cloth-on-cloth contact joins the solve: found before it, and handed to it.
    world = (tmp_path / WORLD).read_text()
    assert world.index("performDeformableCollisionDetection();") < world.index("solveConstraints(timeStep);")
    assert "m_deformableConstraints[i].push_back" in (tmp_path / PROJECTION).read_text()
    # Edges meet edges: found with the faces' self-contacts, one kept per pair, solved with the
    # face-node contacts and pushed apart after the solve.
    assert "m_edgeEdgeConstraints[i].push_back" in (tmp_path / PROJECTION).read_text()
    assert "EdgeEdge(f1, f2);" in (tmp_path / INTERNALS).read_text()
    assert "uniqueEdgeEdgeContacts();" in (tmp_path / SOFT_BODY_CPP).read_text()
    assert "applyEdgeEdgeRepulsion(timeStep, applySpringForce);" in (tmp_path / SOFT_BODY).read_text()
    # The cheaper solve: directions cached where the damping force is computed before each solve,
    # read by the product (Bullet's loop kept as the fallback), the updates in place.
    springs = (tmp_path / MASS_SPRING).read_text()
    assert springs.index("bhg6CacheDirections();") < springs.index("void bhg6CacheDirections()")
    assert "void bhg6UncachedDampingForceDifferential(" in springs
    assert "p[i] = beta * p[i] + r[i];" in (tmp_path / CONJUGATE_RESIDUAL).read_text()


def test_a_source_that_differs_is_refused_and_left_alone(tmp_path):
    originals = {name: [old for old, _ in changes] for name, changes in engine.EDITS.items()}
    originals[SOFT_BODY][1] = "face_penetration |= face->m_constrained;"   # not the 3.2.7 line
    _tree(tmp_path, originals)
    before = {name: (tmp_path / name).read_text() for name in originals}
    with pytest.raises(EngineBuildError, match="source differs"):
        patch_source(tmp_path)
    assert {name: (tmp_path / name).read_text() for name in originals} == before   # no file half-patched
    other = tmp_path / "other"
    _tree(other, setup_line="version='3.2.6',")    # the sources match, the version does not
    before = {name: (other / name).read_text() for name in originals}
    with pytest.raises(EngineBuildError, match="setup.py"):
        patch_source(other)
    assert {name: (other / name).read_text() for name in originals} == before
    with pytest.raises(EngineBuildError, match="missing"):
        patch_source(tmp_path / "elsewhere")


def test_the_installed_engine_is_named():
    version = engine.engine_version()
    assert version.startswith(engine.BASE_VERSION)
    assert engine.cloth_layers_patched() == version.endswith("+" + engine.LABEL)


def test_cloth_contact_repeats_within_one_process_on_the_build():
    """Two sheets dropped on each other, twice in this process: the engine build repeats
    itself to the bit (each body keeps its repulsion shuffle's state: change 5). PyPI's
    wheel keeps that state in one static variable, so its second run parts from the first
    within a few steps (why batches and `bench trial` run every trial in a fresh process)."""
    first, second = (np.concatenate(stacked_sheets(0.006, 30)) for _ in range(2))
    if engine.cloth_layers_patched():
        assert np.array_equal(first, second)
    else:
        assert not np.array_equal(first, second)
