"""Which (tree, properties) pairs `carve verify PATH...` names, and how --shard K/N splits them."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from carve.batch.jobs import Job, collect
from carve.batch.shard import Shard
from carve.errors import CarveError

ROOT = Path(__file__).parent.parent.parent
UNSAFE = ROOT / "trees/unsafe"


def test_a_tree_followed_by_its_properties_is_one_job() -> None:
    jobs = collect([str(ROOT / "trees/fetch_bottle.xml"), str(ROOT / "properties/fetch_bottle.yaml")])
    assert jobs.pairs == (Job(str(ROOT / "trees/fetch_bottle.xml"), str(ROOT / "properties/fetch_bottle.yaml")),)


def test_a_directory_pairs_each_tree_with_the_properties_file_of_its_name(tmp_path: Path) -> None:
    shutil.copytree(UNSAFE, tmp_path / "unsafe")
    (tmp_path / "unsafe/deeper").mkdir()
    shutil.copy(UNSAFE / "parallel_same_arm.xml", tmp_path / "unsafe/deeper/lonely.xml")
    jobs = collect([str(tmp_path)])
    assert [Path(job.tree).name for job in jobs.pairs] == [
        "grasp_before_find.xml", "parallel_same_arm.xml", "unbounded_retry.xml"]
    assert all(Path(job.properties) == Path(job.tree).with_suffix(".yaml") for job in jobs.pairs)
    assert jobs.unpaired == (str(tmp_path / "unsafe/deeper/lonely.xml"),)


def test_a_list_file_names_pairs_relative_to_itself(tmp_path: Path) -> None:
    shutil.copytree(UNSAFE, tmp_path / "unsafe")
    listing = tmp_path / "ci.yaml"
    listing.write_text("- tree: unsafe/unbounded_retry.xml\n  properties: unsafe/unbounded_retry.yaml\n")
    assert collect([str(listing)]).pairs == (
        Job(str(tmp_path / "unsafe/unbounded_retry.xml"), str(tmp_path / "unsafe/unbounded_retry.yaml")),)


def test_a_list_entry_with_a_misspelt_key_is_refused_at_its_line(tmp_path: Path) -> None:
    listing = tmp_path / "ci.yaml"
    listing.write_text("- tree: a.xml\n  propreties: a.yaml\n")
    with pytest.raises(CarveError) as error:
        collect([str(listing)])
    assert str(error.value).startswith(f"{listing}:2:3: error: unknown key 'propreties'")
    assert "did you mean 'properties'?" in str(error.value)


def test_a_tree_without_properties_after_it_is_refused_with_the_usage() -> None:
    with pytest.raises(CarveError, match="not followed by its properties file"):
        collect([str(UNSAFE / "parallel_same_arm.xml")])


def test_a_directory_without_any_paired_tree_says_which_trees_lack_properties(tmp_path: Path) -> None:
    shutil.copy(UNSAFE / "parallel_same_arm.xml", tmp_path / "lonely.xml")
    with pytest.raises(CarveError, match="no properties file beside .*lonely.xml"):
        collect([str(tmp_path)])


def test_a_missing_path_is_refused_with_the_files_beside_it() -> None:
    with pytest.raises(CarveError, match="no such file") as error:
        collect([str(UNSAFE / "parallel_same_armm.xml"), str(UNSAFE / "parallel_same_arm.yaml")])
    assert "parallel_same_arm.xml" in str(error.value)


@pytest.mark.parametrize("text", ["2", "0/3", "4/3", "a/b", "1/0", "1/2/3"])
def test_a_shard_that_is_not_k_of_n_is_refused(text: str) -> None:
    with pytest.raises(CarveError, match="--shard"):
        Shard.parse(text)


@given(st.lists(st.integers(), max_size=60), st.integers(min_value=1, max_value=9))
def test_the_shards_of_a_matrix_check_every_pair_exactly_once_in_near_equal_shares(work: list[int], count: int) -> None:
    shares = [Shard.parse(f"{index}/{count}").select(work) for index in range(1, count + 1)]
    assert sorted(x for share in shares for x in share) == sorted(work)
    assert sum(len(share) for share in shares) == len(work)
    assert max(map(len, shares)) - min(map(len, shares)) <= 1
