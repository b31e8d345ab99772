"""The compiled code's cache is named by every source it is made of (fggrl.kernel.cache): numba keys a cached
function by its own file only, so an edit of the rules alone must still compile the interpreter afresh."""

from fggrl.kernel import cache


def test_the_cache_folder_changes_with_any_source_the_compiled_code_is_made_of(tmp_path, monkeypatch):
    files = [tmp_path / n for n in ("rules.py", "interpreter.py", "judge.py", "codes.py")]
    for f in files:
        f.write_text(f"# {f.name}\n")
    monkeypatch.setattr(cache, "SOURCES", tuple(files))
    cache.digest.cache_clear()
    before = cache.cache_dir()
    files[0].write_text("# rules.py, edited\n")  # the rules alone, as a reading added to them
    cache.digest.cache_clear()
    after = cache.cache_dir()
    cache.digest.cache_clear()
    assert before != after and before.parent == after.parent and after.name.startswith(cache.PREFIX)
