#!/usr/bin/python3
"""rostest: with an invalid start-up parameter (k_crit < k_warn) the LocalCorrector nodelet does not
die: it publishes BLIND (stop) with the reason naming the parameter, and resumes after a valid
dynamic reconfiguration."""
import os
import sys
import unittest

import dynamic_reconfigure.client
import rospy
import rostest


sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bad_input_test import WAIT_S, BadInputTest  # noqa: E402


class InvalidParamsTest(unittest.TestCase):
    setUpClass = classmethod(BadInputTest.setUpClass.__func__)
    send = BadInputTest.send
    decide_on = BadInputTest.decide_on
    good_cloud = BadInputTest.good_cloud
    assert_blind = BadInputTest.assert_blind
    assert_avoids_left = BadInputTest.assert_avoids_left
    assert_manager_alive = BadInputTest.assert_manager_alive

    def test_invalid_start_up_parameter_stops_and_recovers(self):
        self.assertEqual(rospy.get_param("local_corrector/k_crit"), 0.5, "the .test file must set k_crit 0.5")
        state = self.decide_on(self.good_cloud)
        self.assert_blind(state, "invalid k_crit")
        self.assertIn("k_crit", state.reason)
        self.assert_manager_alive()
        client = dynamic_reconfigure.client.Client("local_corrector", timeout=WAIT_S)
        client.update_configuration({"k_crit": 3.0})
        self.assert_avoids_left(self.decide_on(self.good_cloud), "after a valid reconfiguration")


if __name__ == "__main__":
    rospy.init_node("invalid_params_test")
    rostest.rosrun("lidar_local_corrector", "invalid_params_test", InvalidParamsTest, sys.argv)
