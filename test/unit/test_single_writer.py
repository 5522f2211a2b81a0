"""One writer per stream (rov_adaptive_control.single_writer, issue #14): while more than one
publisher writes a stream no message of it is admitted, every writer is named, and
interleaved sequence numbers are counted. No ROS here."""
from rov_adaptive_control.single_writer import SingleWriter, Writer

CONTROLLER = Writer("/adaptive_controller", "01a2")
INTRUDER = Writer("/intruder", "07ff")
SECOND = Writer("/adaptive_controller", "09b0")   # a second controller of the same name


def test_one_writer_is_admitted_with_its_sequence():
    rule = SingleWriter("/rov/wrench", "wrench")
    assert not rule.observe([CONTROLLER], matched=1)
    assert all(rule.admit(seq) for seq in (1, 2, 3, 5))
    assert rule.note() == "" and rule.counters == {
        "writer_conflicts": 0, "refused_writers": 0, "interleavings": 0, "successions": 0,
        "succession_admitted": 0}


def test_a_second_writer_refuses_every_message_and_names_both():
    rule = SingleWriter("/rov/wrench", "wrench")
    rule.observe([CONTROLLER], matched=1)
    assert rule.observe([INTRUDER, CONTROLLER], matched=2)      # the verdict changed
    assert rule.conflict
    assert not any(rule.admit(seq) for seq in range(10))
    assert rule.counters["refused_writers"] == 10 and rule.counters["writer_conflicts"] == 1
    note = rule.note()
    assert note.startswith("2 writers of wrench (/rov/wrench), one allowed: ")
    assert "/adaptive_controller (gid 01a2)" in note and "/intruder (gid 07ff)" in note
    # the intruder leaves: admitted again; a later conflict is counted again
    assert rule.observe([CONTROLLER], matched=1) and not rule.conflict
    assert rule.admit(11)
    rule.observe([CONTROLLER, SECOND], matched=2)
    assert rule.counters["writer_conflicts"] == 2
    assert "(gid 01a2)" in rule.note() and "(gid 09b0)" in rule.note()


def test_the_matched_count_alone_is_a_conflict_before_the_graph_names_the_writer():
    rule = SingleWriter("/rov/odometry", "odometry")
    rule.observe([CONTROLLER], matched=2)
    assert rule.conflict and not rule.admit(1)
    assert rule.note().startswith("2 writers of odometry (/rov/odometry)")


def test_no_writer_is_no_conflict():
    rule = SingleWriter("/rov/wrench", "wrench")
    assert not rule.observe([], matched=0)
    assert not rule.conflict and rule.note() == ""


def test_sequence_numbers_that_do_not_increase_are_refused_as_interleavings():
    """A second writer's messages (a new writer numbers from 1) that come before the graph
    shows it: each one whose number does not increase is refused; the first writer's keep
    going through (the probe's second controller: the last one won in 78 of 200 samples)."""
    rule = SingleWriter("/rov/wrench", "wrench")
    rule.observe([CONTROLLER], matched=1)
    admitted = [rule.admit(seq) for seq in (10, 1, 11, 2, 12, 3)]
    assert admitted == [True, False, True, False, True, False]
    assert rule.counters["interleavings"] == 3 and rule.counters["refused_writers"] == 3
    assert rule.admit(None) and rule.counters["interleavings"] == 3


def test_a_restarted_writer_loses_its_first_message_only():
    rule = SingleWriter("/rov/wrench", "wrench")
    rule.observe([CONTROLLER], matched=1)
    assert all(rule.admit(seq) for seq in range(1, 500))
    assert [rule.admit(seq) for seq in (1, 2, 3)] == [False, True, True]
    assert rule.counters["interleavings"] == 1


# --- succession: a restarted writer while its killed predecessor is still in the graph ---
RESTARTED = Writer("/adaptive_controller", "0c3d")     # the restarted process's publisher


def _dead_and_restarted(silence_s=1.0):
    """The controller wrote 1..1200 at 20 Hz (t = 0.05 .. 60 s), was killed and restarted:
    the graph shows both (the dead one until its lease ends)."""
    rule = SingleWriter("/rov/wrench", "wrench", silence_s=silence_s)
    rule.observe([CONTROLLER], matched=1)
    assert all(rule.admit(seq, now_s=0.05 * seq) for seq in range(1, 1201))
    rule.observe([CONTROLLER, RESTARTED], matched=2)
    return rule


def test_a_restarted_writer_after_the_silence_succeeds_the_dead_one():
    rule = _dead_and_restarted()
    assert rule.conflict and rule.refusing
    assert all(rule.admit(seq, now_s=62.0 + 0.05 * seq) for seq in range(1, 300))
    assert rule.conflict and not rule.refusing
    assert rule.counters["successions"] == 1 and rule.counters["succession_admitted"] == 299
    assert rule.counters["refused_writers"] == 0
    note = rule.note()
    assert note.startswith("succession: /adaptive_controller (gid 0c3d) replaced "
                           "/adaptive_controller (gid 01a2) (silent for 2.0 s)")
    # the dead one's lease ends: the successor is the one writer
    assert rule.observe([RESTARTED], matched=1) and not rule.conflict
    assert rule.incumbent == RESTARTED and rule.admit(300, now_s=80.0)


def test_no_succession_before_the_stream_was_silent_for_the_stale_time():
    """Mutation caught: the silence check dropped (a second writer admitted at once)."""
    rule = _dead_and_restarted(silence_s=5.0)
    assert not any(rule.admit(seq, now_s=60.0 + 0.05 * seq) for seq in range(1, 40))
    assert rule.counters["successions"] == 0 and rule.refusing
    # silent long enough, the newcomer's unbroken run (from 1) is admitted from then on
    assert rule.admit(40, now_s=65.5) and rule.counters["successions"] == 1


def test_an_interleaving_writer_ends_the_succession_for_the_conflict():
    """The incumbent was only stalled: it resumes, its number breaks the newcomer's run, and
    every message is refused again, also the newcomer's; no new succession in this conflict.
    Mutation caught: contiguity not required (any increasing number kept the succession)."""
    rule = _dead_and_restarted()
    assert all(rule.admit(seq, now_s=63.0 + 0.05 * seq) for seq in range(1, 20))
    assert not rule.admit(1201, now_s=64.1)                 # the incumbent again
    assert rule.refusing and rule.counters["successions"] == 1
    later = [rule.admit(seq, now_s=70.0 + 0.05 * seq) for seq in range(20, 60)]
    assert not any(later)
    assert rule.note().startswith("2 writers of wrench")
    # the conflict ends with one writer: the usual rule again
    rule.observe([RESTARTED], matched=1)
    assert rule.admit(60, now_s=80.0)


def test_an_increasing_but_broken_run_ends_the_succession():
    rule = _dead_and_restarted()
    assert rule.admit(1, now_s=63.0) and rule.admit(2, now_s=63.05)
    assert not rule.admit(4, now_s=63.1)        # a gap: another writer's numbers between
    assert not rule.admit(5, now_s=70.0) and rule.refusing


def test_no_succession_for_another_node_a_third_writer_or_a_high_first_number():
    """Mutation caught: the node name or the writer count not checked."""
    rule = SingleWriter("/rov/wrench", "wrench", silence_s=1.0)
    rule.observe([CONTROLLER], matched=1)
    rule.admit(1, now_s=0.0)
    rule.observe([CONTROLLER, INTRUDER], matched=2)
    assert not any(rule.admit(seq, now_s=5.0 + seq) for seq in range(1, 10))
    rule = _dead_and_restarted()
    rule.observe([CONTROLLER, RESTARTED, Writer("/adaptive_controller", "0eee")], matched=3)
    assert not any(rule.admit(seq, now_s=70.0 + seq) for seq in range(1, 10))
    rule = _dead_and_restarted()
    assert not any(rule.admit(seq, now_s=70.0 + seq) for seq in range(500, 510))
    assert rule.counters["successions"] == 0


def test_a_third_writer_in_the_graph_ends_a_succession():
    rule = _dead_and_restarted()
    assert rule.admit(1, now_s=63.0)
    rule.observe([CONTROLLER, RESTARTED, INTRUDER], matched=3)
    assert rule.refusing and not rule.admit(2, now_s=63.05)
    rule.observe([CONTROLLER, RESTARTED], matched=2)          # the third one left
    assert not rule.admit(3, now_s=63.1), "no second succession within one conflict"


def test_without_a_silence_or_a_clock_there_is_no_succession():
    rule = SingleWriter("/rov/wrench", "wrench")              # silence_s None
    rule.observe([CONTROLLER], matched=1)
    rule.admit(1, now_s=0.0)
    rule.observe([CONTROLLER, RESTARTED], matched=2)
    assert not any(rule.admit(seq, now_s=10.0 + seq) for seq in range(1, 5))
    rule = _dead_and_restarted()
    assert not any(rule.admit(seq) for seq in range(1, 5))    # no arrival time
