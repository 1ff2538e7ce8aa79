"""Every loader of saved models and filters refuses a damaged or foreign file with one FormatError
that names the file, and leaves the file as it was."""

import json
import struct
import zipfile

import numpy as np
import pytest

import pathlearn as pl


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """(loader, path of a good file) for a JointModels, a Feedforward and a LearnResult."""
    folder = tmp_path_factory.mktemp("saved")
    model = pl.JointModels(dt=0.016, command_dt=0.008, n_t=(1, 2), g=([0.5, 0.5], [0.2, 0.8]), g0=[0.0, 0.0], noise_std=[1e-5, 1e-5])
    ff = pl.Feedforward.from_coefficients(np.full((2, 3), 0.1), n_t=(1, 2), stride=2, command_dt=0.008)
    run = pl.Run(dt=0.008, command=np.zeros((4, 2)), measured=np.zeros((4, 2)))
    learned = pl.LearnResult(
        runs=(run,), history=(pl.learning.Iteration(0, True, 1.0, np.zeros(2), np.zeros(2), (), None, None),), best_iteration=0, stop_reason="done"
    )
    return {
        "JointModels": (pl.JointModels.load, model.save(folder / "model")),
        "Feedforward": (pl.Feedforward.load, ff.save(folder / "ff")),
        "LearnResult": (pl.LearnResult.load, learned.save(folder / "learned")),
    }


#: Per kind: a metadata key, an array, a metadata value that must be a number, an array that must be finite.
KEYS = {
    "JointModels": {"meta": "n_t", "array": "noise_std", "value": "command_dt", "finite": "noise_std", "finite_match": "noise_std"},
    "Feedforward": {"meta": "n_t", "array": "noise_std", "value": "command_dt", "finite": "noise_std", "finite_match": "noise_std"},
    "LearnResult": {
        "meta": "stop_reason",
        "array": "run0_measured",
        "value": "best_iteration",
        "finite": "run0_command",
        "finite_match": "run 0: command: sample 0",
    },
}
KINDS = sorted(KEYS)


def _rewrite(good, path, edit):
    """A copy of the good .npz at ``path`` with its arrays edited by ``edit(dict) -> dict``."""
    with np.load(good, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    np.savez(path, **edit(arrays))


def _meta(edit):
    def change(arrays):
        meta = json.loads(str(arrays["metadata"]))
        arrays["metadata"] = np.array(json.dumps(edit(meta)))
        return arrays

    return change


DAMAGES = {
    "empty": (lambda good, path: path.write_bytes(b""), "not a readable pathlearn .npz file"),
    "truncated": (lambda good, path: path.write_bytes(good.read_bytes()[: len(good.read_bytes()) // 2]), "not a readable pathlearn .npz file"),
    "text": (lambda good, path: path.write_text("hello"), "not a readable pathlearn .npz file"),
    "bad json": (lambda good, path: _rewrite(good, path, lambda a: {**a, "metadata": np.array("{not json")}), "metadata is not valid JSON"),
    "json list": (lambda good, path: _rewrite(good, path, lambda a: {**a, "metadata": np.array("[1, 2]")}), "got 'list'"),
    "no metadata": (lambda good, path: _rewrite(good, path, lambda a: {k: v for k, v in a.items() if k != "metadata"}), "has no 'metadata' record"),
    "foreign npz": (lambda good, path: np.savez(path, x=np.zeros(3)), "has no 'metadata' record"),
    "pickled objects": (lambda good, path: np.savez(path, metadata=np.array([{"a": 1}], dtype=object)), "not a readable pathlearn .npz file"),
    "other format": (lambda good, path: _rewrite(good, path, _meta(lambda m: {**m, "format": "other"})), "got \\('other'"),
    "future version": (lambda good, path: _rewrite(good, path, _meta(lambda m: {**m, "format_version": 99})), "format version"),
}
#: Damages of one kind's own keys: ``make(good, path, keys)`` and a match with ``{meta}``, ``{array}``, ...
KEYED = {
    "missing key": (lambda good, path, k: _rewrite(good, path, _meta(lambda m: {n: v for n, v in m.items() if n != k["meta"]})), "the key '{meta}' is missing"),
    "missing array": (lambda good, path, k: _rewrite(good, path, lambda a: {n: v for n, v in a.items() if n != k["array"]}), "the key '{array}' is missing"),
    "bad value": (lambda good, path, k: _rewrite(good, path, _meta(lambda m: {**m, k["value"]: "fast"})), "{value}"),
    "nan array": (lambda good, path, k: _rewrite(good, path, lambda a: {**a, k["finite"]: np.full_like(a[k["finite"]], np.nan)}), "{finite_match}"),
}


def _bit_flip(good, path):
    data = bytearray(good.read_bytes())
    with zipfile.ZipFile(good) as z:  # flip one bit in the last byte of the last member's data
        info = z.infolist()[-1]
    name_len, extra_len = struct.unpack("<HH", data[info.header_offset + 26 : info.header_offset + 30])
    data[info.header_offset + 30 + name_len + extra_len + info.compress_size - 1] ^= 0x01
    path.write_bytes(bytes(data))


DAMAGES["bit flip"] = (_bit_flip, "damaged: the checksum of its member")


def _directory_flip(offset: int, mask: int):
    """Flip bits in the first entry of the zip's central directory: its byte 6 (the version
    needed to extract, which zipfile then does not support) or 8 (the flags, bit 0: encrypted)."""

    def damage(good, path):
        data = bytearray(good.read_bytes())
        with zipfile.ZipFile(good) as z:
            data[z.start_dir + offset] ^= mask
        path.write_bytes(bytes(data))

    return damage


DAMAGES["zip version"] = (_directory_flip(6, 0x80), "NotImplementedError")
DAMAGES["encrypted flag"] = (_directory_flip(8, 0x01), "RuntimeError: File 'metadata.npy' is encrypted")


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("damage", sorted(DAMAGES) + sorted(KEYED))
def test_damaged_files_raise_one_format_error_naming_the_file(saved, tmp_path, kind, damage):
    load, good = saved[kind]
    path = tmp_path / "damaged.npz"
    if damage in KEYED:
        make, match = KEYED[damage]
        make(good, path, KEYS[kind])
        match = match.format(**KEYS[kind])
    else:
        make, match = DAMAGES[damage]
        make(good, path)
    before = path.read_bytes()
    with pytest.raises(pl.FormatError, match=match) as info:
        load(path)
    assert str(path) in str(info.value)
    assert isinstance(info.value, ValueError)
    assert path.read_bytes() == before


@pytest.mark.parametrize("kind", KINDS)
def test_missing_file_is_a_file_not_found_error(saved, tmp_path, kind):
    load, _ = saved[kind]
    with pytest.raises(FileNotFoundError, match="no such file"):
        load(tmp_path / "nothing.npz")


@pytest.mark.parametrize("kind", KINDS)
def test_good_files_still_load(saved, kind):
    load, good = saved[kind]
    load(good)


@pytest.mark.parametrize("kind", KINDS)
def test_a_name_is_read_as_given_else_with_npz_appended(saved, tmp_path, kind):
    load, good = saved[kind]
    stem = tmp_path / "saved"
    (tmp_path / "saved.npz").write_bytes(good.read_bytes())
    load(stem)  # saved.npz
    other = tmp_path / "robot.toml"  # a file that exists is read as given: its own error names it
    other.write_text("[robot]\n")
    (tmp_path / "robot.toml.npz").write_bytes(good.read_bytes())
    with pytest.raises(pl.FormatError, match=f"^{other}: not a readable pathlearn .npz file"):
        load(other)
    with pytest.raises(FileNotFoundError, match=f"no such file: '{tmp_path / 'none.toml'}'$"):  # the name given, not none.toml.npz
        load(tmp_path / "none.toml")


def test_a_failed_write_leaves_the_file_that_was_there(saved, tmp_path, monkeypatch):
    _, good = saved["JointModels"]
    model = pl.JointModels.load(good)
    out = tmp_path / "model.npz"
    out.write_bytes(b"mine")

    def savez(fh, **arrays):
        fh.write(b"half a file")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez", savez)
    with pytest.raises(OSError, match="No space left"):
        model.save(out)
    assert out.read_bytes() == b"mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.npz"]  # no temporary left
