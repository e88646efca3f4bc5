"""/biotac_sim/explore_object: goal, feedback per ended trial, result, cancel, bad goals,
concurrent goals (queued in order), and the explore service beside it."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.ros

FAST_SIM = ("-p", "time_scale:=10.0", "-p", "sliding_duration_s:=0.5", "-p", "rest_s:=0.05")
ACTION = "/biotac_sim/explore_object"
TIMEOUT_S = 30.0


def _status():
    from action_msgs.msg import GoalStatus

    return GoalStatus


def test_goal_feedback_in_trial_order_and_result(start_node, client):
    from tactile_interfaces.action import ExploreObject
    from tactile_interfaces.msg import ExplorationTrial

    start_node("biotac_driver_sim", "biotac_sim_node", *FAST_SIM)
    events = client.collect(ExplorationTrial, "/exploration/trial")
    handle, feedback = client.goal(ExploreObject, ACTION, object_name="apple", n_trials=3,
                                   publish_label=True)
    assert handle.accepted
    status, result = client.wait_result(handle, TIMEOUT_S)
    assert status == _status().STATUS_SUCCEEDED, result.message
    assert result.success and len(result.trial_ids) == 3
    assert list(result.trials_finished) == list(result.trial_ids)
    client.spin_for(0.3)  # the feedback published just before the result
    assert [(f.trial_id, f.trials_done, f.trials_total) for f in feedback] == [
        (i, k + 1, 3) for k, i in enumerate(result.trial_ids)]
    ends = [e for e in events if e.phase == ExplorationTrial.PHASE_END]
    assert [e.trial_id for e in ends] == list(result.trial_ids)
    assert {e.object_name for e in ends} == {"apple"}


def test_unknown_object_aborts_with_the_reason_and_the_node_keeps_serving(start_node, client):
    from tactile_interfaces.action import ExploreObject

    proc = start_node("biotac_driver_sim", "biotac_sim_node", *FAST_SIM)
    for fields, reason in [(dict(object_name="banana"), "unknown object 'banana'"),
                           (dict(object_name="apple", n_trials=0), "n_trials")]:
        handle, feedback = client.goal(ExploreObject, ACTION, **fields)
        status, result = client.wait_result(handle, TIMEOUT_S)
        assert status == _status().STATUS_ABORTED
        assert not result.success and reason in result.message
        assert list(result.trial_ids) == [] and feedback == []
    handle, _ = client.goal(ExploreObject, ACTION, object_name="soap", n_trials=1)
    status, result = client.wait_result(handle, TIMEOUT_S)
    assert status == _status().STATUS_SUCCEEDED and len(result.trial_ids) == 1
    assert proc.poll() is None


def test_cancel_drops_the_goals_pending_trials(start_node, client):
    from tactile_interfaces.action import ExploreObject
    from tactile_interfaces.msg import ExplorationTrial

    start_node("biotac_driver_sim", "biotac_sim_node", *FAST_SIM)
    events = client.collect(ExplorationTrial, "/exploration/trial")
    handle, feedback = client.goal(ExploreObject, ACTION, object_name="apple", n_trials=50)
    client.spin_until(lambda: len(feedback) >= 1, TIMEOUT_S, "the first trial's feedback")
    cancel = client.cancel_goal(handle, TIMEOUT_S)
    assert len(cancel.goals_canceling) == 1
    status, result = client.wait_result(handle, TIMEOUT_S)
    assert status == _status().STATUS_CANCELED
    assert not result.success and "cancelled" in result.message
    assert len(result.trial_ids) == 50
    done = len(result.trials_finished)
    assert 1 <= done < 10
    client.spin_for(1.0)  # a trial running at the cancel ends; nothing of the goal follows
    started = {e.trial_id for e in events if e.phase == ExplorationTrial.PHASE_START}
    assert len(started) <= done + 1
    # The hand is free for the next goal at once: the cancelled trials are not in its way.
    handle, _ = client.goal(ExploreObject, ACTION, object_name="soap", n_trials=1)
    status, result = client.wait_result(handle, TIMEOUT_S)
    assert status == _status().STATUS_SUCCEEDED
    assert result.trial_ids[0] == 50


def test_concurrent_goals_are_queued_in_acceptance_order(start_node, client):
    from tactile_interfaces.action import ExploreObject
    from tactile_interfaces.srv import Explore

    start_node("biotac_driver_sim", "biotac_sim_node", *FAST_SIM)
    first, fb_first = client.goal(ExploreObject, ACTION, object_name="apple", n_trials=2)
    second, fb_second = client.goal(ExploreObject, ACTION, object_name="soap", n_trials=2)
    assert first.accepted and second.accepted
    service = client.call(Explore, "/biotac_sim/explore", object_name="apple", n_trials=1)
    assert service.success  # the service still queues beside the action
    status_a, a = client.wait_result(first, TIMEOUT_S)
    status_b, b = client.wait_result(second, TIMEOUT_S)
    assert status_a == status_b == _status().STATUS_SUCCEEDED
    assert max(a.trial_ids) < min(b.trial_ids) < service.trial_ids[0]
    client.spin_for(0.3)
    assert [f.trial_id for f in fb_first] == list(a.trial_ids)
    assert [f.trial_id for f in fb_second] == list(b.trial_ids)
