//! Drawing: a pure function of the [`App`] state, so screens are snapshot-tested.

use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Block, Borders, Chart, Dataset, GraphType, Paragraph, Wrap};
use ratatui::Frame;

use super::app::{App, ChannelStatus, ADVICE_KEYS, SPEEDS_MS};
use crate::stats::moving_average;
use crate::world::{CupPosition, HandObject, Place};

const SMOOTH: usize = 10;

pub fn draw(frame: &mut Frame, app: &App) {
    let rows = Layout::default()
        .direction(Direction::Vertical)
        .constraints([
            Constraint::Length(10),
            Constraint::Min(5),
            Constraint::Length(6),
            Constraint::Length(2),
        ])
        .split(frame.area());
    let top = Layout::default()
        .direction(Direction::Horizontal)
        .constraints([Constraint::Percentage(50), Constraint::Percentage(50)])
        .split(rows[0]);
    table(frame, app, top[0]);
    advice(frame, app, top[1]);
    curve(frame, app, rows[1]);
    log(frame, app, rows[2]);
    help(frame, app, rows[3]);
}

fn title(text: &str) -> Block<'static> {
    Block::default().borders(Borders::ALL).title(Span::styled(
        format!(" {text} "),
        Style::default().add_modifier(Modifier::BOLD),
    ))
}

fn table(frame: &mut Frame, app: &App, area: Rect) {
    let block = title("Table");
    let Some(s) = &app.snapshot else {
        frame.render_widget(Paragraph::new("starting the learner…").block(block), area);
        return;
    };
    let st = s.state;
    let side = |clean: bool| {
        if clean {
            Span::styled("clean", Style::default().fg(Color::Green))
        } else {
            Span::styled("dirty", Style::default().fg(Color::Red))
        }
    };
    let cell = |text: String| format!("{text:^12}");
    let cup_at = |p: CupPosition| if st.cup_position == p { "cup" } else { "" };
    let hand = match st.hand_object {
        HandObject::Empty => "[hand]",
        HandObject::Cup => "[hand+cup]",
        HandObject::Sponge => "[hand+sponge]",
    };
    let hand_at = |p: Place| if st.hand_position == p { hand } else { "" };
    let sponge_home = if st.hand_object == HandObject::Sponge {
        ""
    } else {
        "sponge"
    };
    let lines = vec![
        Line::from(vec![
            Span::raw(cell("left".into())),
            Span::raw("│"),
            Span::raw(cell("home".into())),
            Span::raw("│"),
            Span::raw(cell("right".into())),
        ]),
        Line::from(vec![
            Span::raw("   "),
            side(st.left_clean),
            Span::raw("    │            │   "),
            side(st.right_clean),
        ]),
        Line::from(format!(
            "{}│{}│{}",
            cell(cup_at(CupPosition::Left).into()),
            cell(sponge_home.into()),
            cell(cup_at(CupPosition::Right).into())
        )),
        Line::from(format!(
            "{}│{}│{}",
            cell(hand_at(Place::Left).into()),
            cell(hand_at(Place::Home).into()),
            cell(hand_at(Place::Right).into())
        )),
        Line::from(vec![
            Span::raw("next action: "),
            Span::styled(
                s.next_action.name(),
                Style::default()
                    .fg(Color::Yellow)
                    .add_modifier(Modifier::BOLD),
            ),
            Span::raw(if s.paused {
                "   [paused]"
            } else {
                "   [running]"
            }),
        ]),
        Line::from(format!(
            "episode {}  step {}  reward {:+.2}",
            s.episodes + 1,
            s.step,
            s.episode_reward
        )),
        Line::from(format!("successes {}/{}", app.successes, app.rewards.len())),
    ];
    frame.render_widget(Paragraph::new(lines).block(block), area);
}

fn channel_line(name: &str, status: &ChannelStatus) -> Line<'static> {
    let head = Span::styled(
        format!("{name:<9}"),
        Style::default().add_modifier(Modifier::BOLD),
    );
    let rest = match status {
        ChannelStatus::Off => Span::styled("off", Style::default().fg(Color::DarkGray)),
        ChannelStatus::Idle(t) => Span::raw(t.clone()),
        ChannelStatus::Busy(t) => Span::styled(t.clone(), Style::default().fg(Color::Cyan)),
        ChannelStatus::Result {
            label,
            confidence,
            detail,
        } => Span::raw(format!("{label} {confidence:.2}  {detail}")),
        ChannelStatus::Failed(e) => {
            Span::styled(format!("error: {e}"), Style::default().fg(Color::Red))
        }
    };
    Line::from(vec![head, rest])
}

fn advice(frame: &mut Frame, app: &App, area: Rect) {
    let theta = app
        .snapshot
        .as_ref()
        .map_or(crate::learn::LearnParams::default().theta_min, |s| {
            s.params.learn.theta_min
        });
    let mut lines = vec![
        channel_line("speech", &app.speech),
        channel_line("gesture", &app.gesture),
    ];
    lines.push(match &app.fused {
        Some((a, from)) => Line::from(vec![
            Span::styled("fused    ", Style::default().add_modifier(Modifier::BOLD)),
            Span::raw(format!(
                "{} {:.2} from {from} ({})",
                a.label,
                a.confidence.value(),
                app.fuser.method()
            )),
        ]),
        None => Line::from(format!("fused    none yet ({})", app.fuser.method())),
    });
    match &app.last_advice {
        Some((a, passed)) => {
            let c = a.confidence.value();
            let verdict = if *passed {
                Span::styled(
                    format!("{c:.2} > θmin {theta:.2}: followed"),
                    Style::default().fg(Color::Green),
                )
            } else {
                Span::styled(
                    format!("{c:.2} ≤ θmin {theta:.2}: ignored"),
                    Style::default().fg(Color::Red),
                )
            };
            lines.push(Line::from(vec![
                Span::styled("advice   ", Style::default().add_modifier(Modifier::BOLD)),
                Span::raw(format!("{} {c:.2} ({})", a.label, a.modality)),
            ]));
            lines.push(Line::from(vec![Span::raw("         "), verdict]));
        }
        None => lines.push(Line::from("advice   none yet")),
    }
    let pending = app
        .snapshot
        .as_ref()
        .and_then(|s| s.pending)
        .map_or("none".to_string(), |a| {
            format!("{} for the next step", a.label)
        });
    lines.push(Line::from(format!("pending  {pending}")));
    if let Some(e) = &app.error {
        lines.push(Line::from(Span::styled(
            format!("learner: {e}"),
            Style::default().fg(Color::Red),
        )));
    }
    frame.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: false })
            .block(title("Advice")),
        area,
    );
}

fn curve(frame: &mut Frame, app: &App, area: Rect) {
    let block = title(&format!(
        "Learning curve: reward per episode, moving average of {SMOOTH}"
    ));
    if app.rewards.is_empty() {
        frame.render_widget(Paragraph::new("no episode finished yet").block(block), area);
        return;
    }
    let smoothed = moving_average(&app.rewards, SMOOTH);
    let points: Vec<(f64, f64)> = smoothed
        .iter()
        .enumerate()
        .map(|(i, &v)| ((i + 1) as f64, v))
        .collect();
    let n = points.len().max(2) as f64;
    let lo = smoothed.iter().copied().fold(-1.0, f64::min).floor();
    let datasets = vec![Dataset::default()
        .marker(symbols::Marker::Braille)
        .graph_type(GraphType::Line)
        .style(Style::default().fg(Color::Cyan))
        .data(&points)];
    let chart = Chart::new(datasets)
        .block(block)
        .x_axis(
            Axis::default()
                .title("episode")
                .bounds([1.0, n])
                .labels(vec![Span::raw("1"), Span::raw(format!("{}", n as usize))]),
        )
        .y_axis(Axis::default().bounds([lo, 1.0]).labels(vec![
            Span::raw(format!("{lo:.0}")),
            Span::raw("0"),
            Span::raw("1"),
        ]));
    frame.render_widget(chart, area);
}

fn log(frame: &mut Frame, app: &App, area: Rect) {
    let height = area.height.saturating_sub(2) as usize;
    let lines: Vec<Line> = app
        .log
        .iter()
        .skip(app.log.len().saturating_sub(height))
        .map(|l| Line::from(l.clone()))
        .collect();
    let name = match &app.journal {
        Some(j) => format!("Log (journal {j})"),
        None => "Log".to_string(),
    };
    frame.render_widget(Paragraph::new(lines).block(title(&name)), area);
}

fn help(frame: &mut Frame, app: &App, area: Rect) {
    let keys: Vec<String> = ADVICE_KEYS
        .iter()
        .map(|(k, l)| format!("{k} {l}"))
        .collect();
    let speed = match SPEEDS_MS[app.speed] {
        0 => "fastest".to_string(),
        ms => format!("{ms} ms/step"),
    };
    let lines = vec![
        Line::from(format!("advice: {}", keys.join("  "))),
        Line::from(format!(
            "space step  enter run/pause  +/- speed ({speed})  t talk  w recording  f gesture  s save  q quit"
        )),
    ];
    frame.render_widget(
        Paragraph::new(lines).style(Style::default().fg(Color::Gray)),
        area,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::advice::{Advice, Label};
    use crate::engine::{Engine, Event, Params};
    use crate::tui::worker::{Snapshot, Update};
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;

    fn screen(app: &App) -> String {
        screen_of(app, 100, 32)
    }

    fn screen_of(app: &App, width: u16, height: u16) -> String {
        let mut t = Terminal::new(TestBackend::new(width, height)).unwrap();
        t.draw(|f| draw(f, app)).unwrap();
        let buf = t.backend().buffer().clone();
        (0..buf.area.height)
            .map(|y| {
                (0..buf.area.width)
                    .map(|x| buf[(x, y)].symbol().to_string())
                    .collect::<String>()
                    .trim_end()
                    .to_string()
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    fn app_after(events: Vec<Event>) -> App {
        let mut engine = Engine::new(4, Params::default()).unwrap();
        let mut app = App::new(Some("sessions/test.jsonl".into()));
        for e in events {
            let records = engine.apply(e);
            app.update(Update::Records(records));
        }
        app.update(Update::Snapshot(Snapshot {
            state: engine.state(),
            next_action: engine.next_action(),
            episodes: engine.episodes(),
            step: engine.steps_in_episode(),
            episode_reward: engine.episode_reward(),
            pending: engine.pending_advice().copied(),
            paused: true,
            params: engine.params(),
            q_hash: engine.learner().q.hash(),
        }));
        app
    }

    #[test]
    fn the_start_screen() {
        let app = app_after(vec![]);
        let s = screen(&app);
        assert!(s.contains("next action:"));
        assert!(s.contains("no episode finished yet"));
        insta::assert_snapshot!("start", s);
    }

    #[test]
    fn advice_and_episodes_show_on_screen() {
        let mut events = vec![Event::RunEpisodes { count: 12 }];
        events.push(Event::Advise {
            advice: Advice::keystroke(Label::Get),
            input: None,
        });
        let app = app_after(events);
        let s = screen(&app);
        assert!(s.contains("get 1.00 (keystroke)"), "{s}");
        assert!(s.contains("1.00 > θmin 0.25: followed"), "{s}");
        assert!(s.contains("pending  get for the next step"), "{s}");
        assert!(s.contains("episode 13"), "{s}");
        assert_eq!(app.rewards.len(), 12);
        insta::assert_snapshot!("after_12_episodes", s);
    }

    #[test]
    fn an_80x24_terminal_still_shows_the_next_action_and_the_advice() {
        let app = app_after(vec![Event::Advise {
            advice: Advice::keystroke(Label::Clean),
            input: None,
        }]);
        let s = screen_of(&app, 80, 24);
        assert!(s.contains("next action:"), "{s}");
        assert!(s.contains("pending  clean"), "{s}");
        assert!(s.contains("q quit") || s.contains("space step"), "{s}");
    }
}
