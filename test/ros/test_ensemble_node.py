#!/usr/bin/python3
"""forecast_node with ~ensemble/members: inundation probability from the members in FlowForecast and in the
OccupancyGrid (0-100), the percentile layers ordered, members and seed reported, the deterministic layers kept."""
import math

import rostest

from lava_test_support import CRATER, NodeTest, budget_error

MEMBERS = 3


class EnsembleNode(NodeTest):

    def test_ensemble_layers(self):
        h = self.h
        n = h.count()
        h.vent('crater_floor', CRATER, 50.0)  # effusion_rate_stddev: 10% of the rate
        f = h.forecast_after(n, lambda f: f.erupted_volume > 0, what='an ensemble forecast')
        self.assertEqual(f.ensemble_members, MEMBERS)
        self.assertEqual(f.ensemble_seed, 11)
        cells = f.info.width * f.info.height
        for layer in ('inundation_probability', 'arrival_time_p10', 'arrival_time_p50', 'arrival_time_p90',
                      'thickness_mean', 'thickness_p90', 'thickness'):
            self.assertEqual(len(getattr(f, layer)), cells, layer)
        shares = set(round(p * MEMBERS, 4) for p in f.inundation_probability if not math.isnan(p))
        self.assertTrue(shares <= {0.0, 1.0, 2.0, 3.0}, 'probabilities are shares of %d members: %r' % (MEMBERS, shares))
        self.assertIn(3.0, shares)
        ordered = 0
        for a, b, c in zip(f.arrival_time_p10, f.arrival_time_p50, f.arrival_time_p90):
            if not math.isnan(c):
                self.assertLessEqual(a, b)
                self.assertLessEqual(b, c)
                ordered += 1
        self.assertGreater(ordered, 0, 'no cell reached by every member')
        self.assertLess(budget_error(f), 1e-9, 'the deterministic budget')
        occ = h.wait(lambda: h.inundation if h.inundation is not None and 100 in h.inundation.data else None, 30,
                     'a latched inundation grid with certain cells')
        self.assertTrue(set(occ.data) <= {-1, 0, 33, 67, 100}, sorted(set(occ.data)))
        d = h.wait(lambda: h.diag if float(h.diag.get('ensemble wall time [s]', '0')) > 0 else None, 20,
                   'the ensemble in the diagnostics')
        self.assertEqual(d['ensemble members'], str(MEMBERS))
        self.assertEqual(d['ensemble seed'], '11')


if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'ensemble_node', EnsembleNode)
