"""tactile_interfaces matches the layouts that robot software already reads."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.ros


def _fields(cls: type) -> dict[str, str]:
    return dict(cls.get_fields_and_field_types())


def test_biotac_is_field_for_field_the_shadow_layout():
    from tactile_interfaces.msg import Biotac

    assert _fields(Biotac) == {
        "pac0": "int16",
        "pac1": "int16",
        "pac": "sequence<int16>",
        "pdc": "int16",
        "tac": "int16",
        "tdc": "int16",
        "electrodes": "sequence<int16>",
    }


def test_biotac_all_has_header_and_five_tactiles():
    from tactile_interfaces.msg import BiotacAll

    fields = _fields(BiotacAll)
    assert fields["header"] == "std_msgs/Header"
    assert fields["tactiles"] == "tactile_interfaces/Biotac[5]"
    assert len(BiotacAll().tactiles) == 5


@pytest.mark.parametrize(
    "name",
    ["TrainPriors", "AddSample", "Classify", "ResetTask", "SaveModels", "LoadModels",
     "GetStatus", "Explore"],
)
def test_every_service_answers_success_and_message(name):
    import tactile_interfaces.srv as srv

    response = getattr(srv, name).Response
    fields = _fields(response)
    assert fields["success"] == "boolean"
    assert fields["message"] == "string"


def test_descriptor_and_recognition_fields():
    from tactile_interfaces.msg import ExplorationTrial, TextureDescriptor, TextureRecognition

    d = _fields(TextureDescriptor)
    assert d["values"] == "sequence<double>"
    assert d["names"] == "sequence<string>"
    assert {"header", "trial_id", "fingers", "label"} <= set(d)
    r = _fields(TextureRecognition)
    assert {"header", "trial_id", "label", "classes", "scores", "confidence", "unknown"} <= set(r)
    e = _fields(ExplorationTrial)
    assert {"header", "trial_id", "phase", "object_name", "sliding_fingers",
            "holding_fingers"} <= set(e)
    assert ExplorationTrial.PHASE_START != ExplorationTrial.PHASE_END


def test_actions_have_the_documented_goal_feedback_and_result():
    from tactile_interfaces.action import ExploreObject, FitPriors, RecognizeObject

    assert _fields(ExploreObject.Goal) == {
        "object_name": "string", "n_trials": "uint32", "publish_label": "boolean"}
    assert ExploreObject.Goal().n_trials == 1
    assert set(_fields(ExploreObject.Feedback)) == {"trial_id", "trials_done", "trials_total"}
    assert {"success", "message", "trial_ids"} <= set(_fields(ExploreObject.Result))
    goal = _fields(RecognizeObject.Goal)
    assert {"object_name", "n_trials", "label"} <= set(goal)
    assert RecognizeObject.Goal().n_trials == 1
    assert {"trial_id", "trials_done", "trials_total"} <= set(_fields(RecognizeObject.Feedback))
    assert {"success", "message", "label", "confidence", "unknown", "classes", "scores",
            "trial_ids"} <= set(_fields(RecognizeObject.Result))
    assert set(_fields(FitPriors.Feedback)) == {"candidates_done", "candidates_total"}
    import tactile_interfaces.srv as srv

    assert _fields(FitPriors.Goal) == _fields(srv.TrainPriors.Request)
    assert _fields(FitPriors.Result) == _fields(srv.TrainPriors.Response)
