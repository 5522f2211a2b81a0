"""One writer per stream: the wrench that reaches the vehicle, and the odometry and reference
window the law takes, each come from exactly one publisher, or are not used.

Any local process can publish on any topic, and a message does not say who wrote it: rclpy
7.1.6's MessageInfo carries time stamps and sequence numbers, no publisher GID. The ROS graph
does say who writes a topic (each publisher's node name and GID), so the rule decides from
the graph: SingleWriter is handed the topic's writers (ros/writer_watch.py polls the graph
and the reader's matched-publisher count) and, while more than one is there, admits no
message and names every writer. What the reader does instead is its own rule: the plant
applies its stale-policy wrench, the controller refuses the input (and so fails safe on
stale input). The publication sequence numbers are checked too: one writer numbers its
messages 1, 2, 3, ...; a number that does not increase means another writer's message (seen
before the graph shows its writer: the reader's matched count can lag the first data) or a
restarted writer's first one, and is refused and counted as an interleaving.

Succession: a node killed without a clean exit (SIGKILL, a crash) stays in the graph until
DDS gives up on its participant (Fast DDS: a 20 s lease), so its restarted process would be
refused all that time. A newcomer is admitted as the successor of the writer it replaces
while all of this holds, checked at each message:
  - the graph shows exactly two writers, the one that was alone before (the incumbent) and
    one new writer with the same node name (and the reader is matched with at most two);
  - at the newcomer's first admitted message, the incumbent had spoken (a message was
    admitted) and no message had been admitted for at least silence_s since (the reader's own
    stale timeout: the incumbent fell silent);
  - the newcomer's numbers began low (at most SUCCESSOR_FIRST_MAX: a new writer numbers from
    1) and each message's number is the previous message's plus one.
A number that is not (a live incumbent that resumes, any other writer interleaving), a third
writer or another node name ends the succession: every message is refused again until the
graph shows one writer, and no new succession starts within that conflict. Once the dead
writer leaves the graph the successor is the one writer. So a succession admits only one
writer's unbroken stream, and only while the stream it replaces is silent; no message can
start one that outlives the conflict.

No ROS here (pure tests: test/unit/test_single_writer.py).
"""
from dataclasses import dataclass

SUCCESSOR_FIRST_MAX = 100   # a successor's run of numbers starts at most here (a new writer: 1)


@dataclass(frozen=True)
class Writer:
    """One publisher of a topic: node = its node's fully qualified name (/namespace/name),
    gid = its endpoint GID in hex (one per publisher, also of two publishers of one node)."""
    node: str
    gid: str

    def __str__(self) -> str:
        return f"{self.node} (gid {self.gid})"


class SingleWriter:
    """The rule for one stream.

    topic : the resolved topic name the reader uses (for the messages); what : the stream in
    words ("wrench", "odometry"). A writer watching its own output topic (a controller: two
    controllers on one vehicle) uses the same rule and only states the conflict.

    silence_s : the succession's silence (see the module docstring), s of the clock that
    admit's now_s counts; None: no succession (every conflict refuses all).
    """

    def __init__(self, topic: str, what: str, silence_s=None):
        self.topic = topic
        self.what = what
        self.silence_s = silence_s
        self.writers = ()
        self.matched = 0
        self.counters = {"writer_conflicts": 0, "refused_writers": 0, "interleavings": 0,
                         "successions": 0, "succession_admitted": 0}
        self._last_sequence = None
        self._run_first = None          # the first number of the current contiguous run
        self.incumbent = None           # the writer that was alone last
        self.successor = None           # the newcomer while a succession admits it
        self.succession_note = ""       # the last succession, in words
        self._succession_over = False   # ended within this conflict: none starts again
        self._last_admitted_s = None

    @property
    def conflict(self) -> bool:
        """More than one writer: by the graph, or by the count of writers matched with the
        reader (which can run ahead of the graph's names)."""
        return max(len(self.writers), self.matched) > 1

    @property
    def refusing(self) -> bool:
        """A conflict that no succession resolves: no message is admitted."""
        return self.conflict and self.successor is None

    def observe(self, writers, matched: int = 0) -> bool:
        """A new view: the topic's writers (Writer, any order) and how many the reader is
        matched with (0 when not known); True when the verdict changed (a conflict began or
        ended), counting each conflict that begins."""
        before = self.conflict
        self.writers = tuple(sorted(writers, key=lambda w: (w.node, w.gid)))
        self.matched = int(matched)
        if self.conflict and not before:
            self.counters["writer_conflicts"] += 1
        if not self.conflict:
            if len(self.writers) == 1:
                if self.successor is not None and self.writers[0] == self.successor:
                    self.succession_note = f"{self.successor} succeeded {self.incumbent}"
                self.incumbent = self.writers[0]
            self.successor = None
            self._succession_over = False
        elif self.successor is not None and not self._pair_holds(self.successor):
            self._end_succession()
        return self.conflict != before

    def _newcomer(self):
        """The one writer beside the incumbent, of the incumbent's node name, or None."""
        if self.incumbent is None or len(self.writers) != 2 or self.matched > 2 or \
                self.incumbent not in self.writers:
            return None
        other = self.writers[0] if self.writers[1] == self.incumbent else self.writers[1]
        return other if other.node == self.incumbent.node else None

    def _pair_holds(self, successor) -> bool:
        return self._newcomer() == successor

    def _end_succession(self) -> None:
        self.succession_note = f"succession of {self.successor} ended: refused again"
        self.successor = None
        self._succession_over = True

    def _succeeds(self, sequence, contiguous: bool, now_s) -> bool:
        """Whether a message with this number, in a conflict, is the successor's."""
        if self.successor is not None:
            if contiguous and self._pair_holds(self.successor):
                return True
            self._end_succession()
            return False
        newcomer = self._newcomer()
        if (newcomer is None or self._succession_over or self.silence_s is None or
                now_s is None or sequence is None or self._run_first is None or
                self._run_first > SUCCESSOR_FIRST_MAX or self._last_admitted_s is None or
                now_s - self._last_admitted_s < self.silence_s):
            return False
        self.successor = newcomer
        self.counters["successions"] += 1
        self.succession_note = (
            f"succession: {newcomer} replaced {self.incumbent} (silent for "
            f"{now_s - self._last_admitted_s:.1f} s), from its message number {sequence}")
        return True

    def admit(self, sequence=None, now_s=None) -> bool:
        """Whether a message that arrived now may be used: only while one writer is there,
        and only when its publication sequence number (sequence; None: unknown) increases
        over the previous message's. A number that does not is an interleaving: another
        writer's message (a new writer numbers from 1) that came before the graph showed the
        writer, or the first message of a restarted writer; it is refused and counted, and
        the next one is compared with it (so a restarted writer loses one message). In a
        conflict, only a successor's message is admitted (the module docstring; now_s: the
        arrival time, s, on the clock of silence_s). Each refusal is counted."""
        previous = self._last_sequence
        contiguous = sequence is not None and previous is not None and sequence == previous + 1
        if sequence is not None:
            self._last_sequence = sequence
            if not contiguous:
                self._run_first = sequence
        if self.conflict:
            if not self._succeeds(sequence, contiguous, now_s):
                self.counters["refused_writers"] += 1
                return False
            self.counters["succession_admitted"] += 1
        elif sequence is not None and previous is not None and sequence <= previous:
            self.counters["interleavings"] += 1
            self.counters["refused_writers"] += 1
            return False
        if now_s is not None:
            self._last_admitted_s = now_s
        return True

    def note(self) -> str:
        """'' with one writer (or none); the succession while one admits a newcomer; else
        the error, naming every writer."""
        if not self.conflict:
            return ""
        if self.successor is not None:
            return (f"{self.succession_note} ({self.counters['succession_admitted']} "
                    f"admitted; its predecessor is still in the graph)")
        names = "; ".join(map(str, self.writers)) or "names not yet in the graph"
        return (f"{max(len(self.writers), self.matched)} writers of {self.what} "
                f"({self.topic}), one allowed: {names}")
