"""ROV_PROFILE_DIR: the block profiled and its statistics written, or nothing at all."""
import os
import pstats

from rov_adaptive_control.ros.profiling import PROFILE_VARIABLE, profiled


def _work():
    return sum(i * i for i in range(1000))


def test_unset_means_no_profiler_and_no_file(tmp_path):
    with profiled("Node", environ={}) as profiler:
        _work()
    assert profiler is None and list(tmp_path.iterdir()) == []


def test_set_writes_the_blocks_statistics_even_when_it_raises(tmp_path):
    directory = tmp_path / "profiles"
    try:
        with profiled("PlantNode", environ={PROFILE_VARIABLE: str(directory)}) as profiler:
            _work()
            raise KeyboardInterrupt
    except KeyboardInterrupt:
        pass
    assert profiler is not None
    path = directory / f"PlantNode-{os.getpid()}.prof"
    names = {func[2] for func in pstats.Stats(str(path)).stats}
    assert "_work" in names
