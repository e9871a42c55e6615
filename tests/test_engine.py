"""The engine build's source change (app/engine.py) applies exactly, and only where meant."""
import pytest

from app import engine
from app.engine import EngineBuildError, patch_source


ORIGINALS = tuple(old for old, _ in engine.EDITS)


def _tree(tmp_path, header_lines=ORIGINALS, setup_line=engine.SETUP_VERSION):
    header = tmp_path / engine.HEADER
    header.parent.mkdir(parents=True)
    body = "".join(f"\t\t\t{line}\n" for line in header_lines)
    header.write_text(f"void applyRepulsionForce() {{\n{body}\t\t\tfor (;;) {{}}\n}}\n")
    (tmp_path / "setup.py").write_text(f"setup(\n    name='pybullet',\n    {setup_line}\n)\n")
    return header


def test_the_patch_changes_the_two_lines_and_labels_the_version(tmp_path):
    header = _tree(tmp_path)
    patch_source(tmp_path)
    text = header.read_text()
    assert not any(old in text for old in ORIGINALS)
    assert "node_penetration = 0;" in text and "face_penetration |= 0;" in text
    assert text.count("\n") == 5   # two lines replaced, nothing added
    assert f"version='{engine.PATCHED_VERSION}'," in (tmp_path / "setup.py").read_text()


def test_a_source_that_differs_is_refused_and_left_alone(tmp_path):
    header = _tree(tmp_path, header_lines=(ORIGINALS[0], "face_penetration |= face->m_constrained;"))
    before = header.read_text()
    with pytest.raises(EngineBuildError, match="source differs"):
        patch_source(tmp_path)
    assert header.read_text() == before
    other = tmp_path / "other"
    other.mkdir()
    header = _tree(other, setup_line="version='3.2.6',")    # the header matches, the version does not
    before = header.read_text()
    with pytest.raises(EngineBuildError, match="setup.py"):
        patch_source(other)
    assert header.read_text() == before
    with pytest.raises(EngineBuildError, match="missing"):
        patch_source(tmp_path / "elsewhere")


def test_the_installed_engine_is_named():
    version = engine.engine_version()
    assert version.startswith(engine.BASE_VERSION)
    assert engine.cloth_layers_patched() == version.endswith("+" + engine.LABEL)
