"""The recording sender must stop at the stop mark even when messages follow it."""

import queue

from runtime.pipeline.sinks import _STOP, RecordingSinks


def _sender_with(items) -> RecordingSinks:
    ps = RecordingSinks.__new__(RecordingSinks)  # only the queue logic; no sinks, no thread
    ps.q = queue.SimpleQueue()
    for it in items:
        ps.q.put(it)
    return ps


def test_stop_mark_in_the_middle_of_a_batch_ends_the_loop():
    ps = _sender_with(["a", "b", _STOP, "late log line"])
    assert ps._next_batch() == (["a", "b"], True)


def test_batches_are_bounded_and_stop_comes_through_alone():
    ps = _sender_with([*range(600), _STOP])
    first, stop = ps._next_batch()
    assert len(first) == 512 and not stop
    rest, stop = ps._next_batch()
    assert rest == list(range(512, 600)) and stop
