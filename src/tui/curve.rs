//! The learning curve as the screen keeps it: a moving average of the episode rewards,
//! decimated into at most [`Curve::CAPACITY`] points, so memory and drawing time stay the same
//! after a hundred or a million episodes.

use std::collections::VecDeque;

/// Episodes in the moving average.
pub const SMOOTH: usize = 10;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Curve {
    /// The last [`SMOOTH`] rewards, for the moving average.
    recent: VecDeque<f64>,
    recent_sum: f64,
    /// (last episode of the bucket, mean of the moving average over the bucket).
    points: Vec<(f64, f64)>,
    /// Episodes per point; doubles each time the points are halved.
    bucket: usize,
    open_sum: f64,
    open_count: usize,
    episodes: usize,
    lowest: f64,
}

impl Curve {
    /// The most points kept; twice the widest panel's braille columns is plenty.
    pub const CAPACITY: usize = 1024;

    pub fn new() -> Curve {
        Curve {
            bucket: 1,
            ..Curve::default()
        }
    }

    /// Takes in the reward of one finished episode.
    pub fn push(&mut self, reward: f64) {
        self.recent.push_back(reward);
        self.recent_sum += reward;
        if self.recent.len() > SMOOTH {
            self.recent_sum -= self.recent.pop_front().unwrap_or(0.0);
        }
        let smoothed = self.recent_sum / self.recent.len() as f64;
        self.episodes += 1;
        self.lowest = self.lowest.min(smoothed);
        self.open_sum += smoothed;
        self.open_count += 1;
        if self.open_count == self.bucket.max(1) {
            self.close_bucket();
        }
    }

    fn close_bucket(&mut self) {
        self.points
            .push((self.episodes as f64, self.open_sum / self.open_count as f64));
        self.open_sum = 0.0;
        self.open_count = 0;
        if self.points.len() == Self::CAPACITY {
            // Halve: each pair of points becomes their mean, at the later one's episode.
            self.points = self
                .points
                .chunks(2)
                .map(|p| {
                    (
                        p[p.len() - 1].0,
                        p.iter().map(|q| q.1).sum::<f64>() / p.len() as f64,
                    )
                })
                .collect();
            self.bucket = self.bucket.max(1) * 2;
        }
    }

    /// Episodes taken in.
    pub fn episodes(&self) -> usize {
        self.episodes
    }

    /// The points to draw (episode, smoothed reward), the unfinished bucket last.
    pub fn points(&self) -> Vec<(f64, f64)> {
        let mut p = self.points.clone();
        if self.open_count > 0 {
            p.push((self.episodes as f64, self.open_sum / self.open_count as f64));
        }
        p
    }

    /// The lowest smoothed reward so far (at most 0).
    pub fn lowest(&self) -> f64 {
        self.lowest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_curve_is_the_moving_average_while_it_fits() {
        let mut c = Curve::new();
        for r in [1.0, -1.0, 1.0] {
            c.push(r);
        }
        assert_eq!(c.points(), vec![(1.0, 1.0), (2.0, 0.0), (3.0, 1.0 / 3.0)]);
    }

    #[test]
    fn a_hundred_thousand_episodes_stay_under_capacity_and_keep_the_mean() {
        let mut c = Curve::new();
        for i in 0..100_000 {
            c.push(if i % 2 == 0 { 1.0 } else { 0.0 });
        }
        let p = c.points();
        assert!(p.len() <= Curve::CAPACITY, "{}", p.len());
        assert!(p.len() >= Curve::CAPACITY / 4);
        assert_eq!(p.last().unwrap().0, 100_000.0);
        // Past the first SMOOTH episodes the moving average of 1, 0, 1, 0… is 0.5.
        assert!(
            p[10..].iter().all(|&(_, v)| (v - 0.5).abs() < 0.06),
            "{:?}",
            &p[..12]
        );
        assert!(p.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
