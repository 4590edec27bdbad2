//! Pacing and playback: which simulation time the stream has reached.
//!
//! The stream follows simulation time at `speed` times the wall clock (`speed` 0: as
//! fast as possible); play, pause and seek (the app's playback controls) move that time.
//! The clock decides only *when*; the messages come from the recording in log-time order.

use foxglove::websocket::{PlaybackCommand, PlaybackControlRequest, PlaybackState, PlaybackStatus};
use std::time::{Duration, Instant};

/// Where the stream is in simulation time.
#[derive(Debug, Clone)]
pub struct Clock {
    playing: bool,
    /// Simulation seconds per wall second; 0: as fast as possible.
    speed: f64,
    /// Simulation time (ns) at `anchor`.
    base_ns: u64,
    anchor: Instant,
    /// Simulation time of the run's last message (ns).
    end_ns: u64,
    /// A seek not yet applied to the stream's position.
    seek: Option<u64>,
    /// The speed the app last asked for (its own default is 1).
    app_speed: f32,
}

impl Clock {
    /// A clock at the start, paused, at `speed`.
    pub fn new(speed: f64, now: Instant) -> Self {
        Clock { playing: false, speed, base_ns: 0, anchor: now, end_ns: 0, seek: None, app_speed: 1.0 }
    }

    /// Simulation time reached at `now` (ns); [`u64::MAX`] while playing as fast as possible.
    pub fn now_ns(&self, now: Instant) -> u64 {
        if !self.playing {
            self.base_ns
        } else if self.speed == 0.0 {
            u64::MAX
        } else {
            let dt = now.saturating_duration_since(self.anchor).as_secs_f64() * self.speed;
            self.base_ns.saturating_add((dt * 1e9) as u64)
        }
    }

    /// Wall time until simulation time `t_ns` is reached (`None` while paused).
    pub fn until(&self, t_ns: u64, now: Instant) -> Option<Duration> {
        if !self.playing {
            return None;
        }
        let reached = self.now_ns(now);
        if reached >= t_ns {
            return Some(Duration::ZERO);
        }
        Some(Duration::from_secs_f64((t_ns - reached) as f64 * 1e-9 / self.speed))
    }

    /// The run now held ends at `end_ns` (seeks stop there).
    pub fn set_end(&mut self, end_ns: u64) {
        self.end_ns = end_ns;
    }

    /// Plays a run of `end_ns` from its start.
    pub fn restart(&mut self, end_ns: u64, now: Instant) {
        self.end_ns = end_ns;
        self.base_ns = 0;
        self.anchor = now;
        self.playing = true;
        self.seek = None;
    }

    /// Whether the stream is playing.
    pub fn playing(&self) -> bool {
        self.playing
    }

    /// The stream reached the run's end: it stops there.
    pub fn ended(&mut self, now: Instant) {
        self.base_ns = self.now_ns(now).min(self.end_ns);
        self.playing = false;
    }

    /// The seek to apply, once.
    pub fn take_seek(&mut self) -> Option<u64> {
        self.seek.take()
    }

    /// Applies an app's playback request: seek first, then the app's speed (when the
    /// user changed it there; until then `--speed` holds), then play or pause.
    pub fn request(&mut self, r: &PlaybackControlRequest, now: Instant) -> PlaybackState {
        let at = self.now_ns(now).min(self.end_ns);
        self.base_ns = at;
        self.anchor = now;
        let at_end = at >= self.end_ns;
        if let Some(t) = r.seek_time {
            self.base_ns = t.min(self.end_ns);
            self.seek = Some(self.base_ns);
        }
        if r.playback_speed.is_finite() && r.playback_speed > 0.0 && r.playback_speed != self.app_speed {
            self.app_speed = r.playback_speed;
            self.speed = f64::from(r.playback_speed);
        }
        match r.playback_command {
            PlaybackCommand::Play => {
                if at_end && r.seek_time.is_none() {
                    // Play at the end starts the run again.
                    self.base_ns = 0;
                    self.seek = Some(0);
                }
                self.playing = true;
            }
            PlaybackCommand::Pause => self.playing = false,
        }
        let mut s = self.state(now);
        s.did_seek = self.seek.is_some();
        s.request_id = Some(r.request_id.clone());
        s
    }

    /// The playback state to tell clients.
    pub fn state(&self, now: Instant) -> PlaybackState {
        let t = self.now_ns(now).min(self.end_ns);
        let status = if self.playing {
            PlaybackStatus::Playing
        } else if t >= self.end_ns {
            PlaybackStatus::Ended
        } else {
            PlaybackStatus::Paused
        };
        PlaybackState { status, current_time: t, playback_speed: self.speed as f32, did_seek: false, request_id: None }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(cmd: PlaybackCommand, speed: f32, seek: Option<u64>) -> PlaybackControlRequest {
        PlaybackControlRequest { playback_command: cmd, playback_speed: speed, seek_time: seek, request_id: "r".into() }
    }

    #[test]
    fn the_clock_follows_speed_pauses_and_seeks() {
        let t0 = Instant::now();
        let mut c = Clock::new(0.5, t0);
        assert_eq!(c.now_ns(t0 + Duration::from_secs(1)), 0, "paused until a run starts");
        c.restart(2_000_000_000, t0);
        assert_eq!(c.now_ns(t0 + Duration::from_secs(1)), 500_000_000);
        assert_eq!(c.until(1_000_000_000, t0 + Duration::from_secs(1)), Some(Duration::from_secs(1)));
        let s = c.request(&req(PlaybackCommand::Pause, 1.0, None), t0 + Duration::from_secs(1));
        assert_eq!((s.status, s.current_time, s.did_seek), (PlaybackStatus::Paused, 500_000_000, false));
        assert_eq!(c.now_ns(t0 + Duration::from_secs(5)), 500_000_000);
        assert_eq!(c.until(1, t0), None);
        // A seek while paused, then play at the app's new speed.
        let s = c.request(&req(PlaybackCommand::Play, 2.0, Some(1_500_000_000)), t0 + Duration::from_secs(5));
        assert_eq!((s.status, s.current_time, s.did_seek), (PlaybackStatus::Playing, 1_500_000_000, true));
        assert_eq!(c.take_seek(), Some(1_500_000_000));
        assert_eq!(c.take_seek(), None);
        assert_eq!(c.now_ns(t0 + Duration::from_millis(5100)), 1_700_000_000);
        // Beyond the end: the seek stops at the end; Play there starts again.
        c.request(&req(PlaybackCommand::Pause, 2.0, Some(9_000_000_000)), t0 + Duration::from_secs(6));
        assert_eq!(c.take_seek(), Some(2_000_000_000));
        assert_eq!(c.state(t0 + Duration::from_secs(6)).status, PlaybackStatus::Ended);
        c.request(&req(PlaybackCommand::Play, 2.0, None), t0 + Duration::from_secs(7));
        assert_eq!(c.take_seek(), Some(0));
    }

    #[test]
    fn speed_zero_reaches_every_time_at_once_and_the_apps_default_speed_keeps_ours() {
        let t0 = Instant::now();
        let mut c = Clock::new(0.0, t0);
        c.restart(1_000, t0);
        assert_eq!(c.now_ns(t0), u64::MAX);
        assert_eq!(c.until(u64::MAX - 1, t0), Some(Duration::ZERO));
        let s = c.request(&req(PlaybackCommand::Play, 1.0, None), t0);
        assert_eq!(s.playback_speed, 0.0, "the app's default 1.0 does not replace --speed");
        c.ended(t0);
        assert_eq!(c.state(t0).status, PlaybackStatus::Ended);
        assert_eq!(c.state(t0).current_time, 1_000);
    }
}
