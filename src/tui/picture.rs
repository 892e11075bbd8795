//! The README's picture of the trainer screen, `docs/screen.svg`: the screen drawn by the
//! program itself (ratatui's test backend) in the middle of a first lesson, each cell's symbol
//! and colours written as SVG. A test keeps the committed picture the program's;
//! `scripts/make-screen-picture` draws it again after a change to the screen.

#[cfg(test)]
mod tests {
    use std::fmt::Write as _;
    use std::path::Path;

    use ratatui::backend::TestBackend;
    use ratatui::buffer::Buffer;
    use ratatui::style::{Color, Modifier};
    use ratatui::Terminal;

    use crate::advice::{Advice, Label};
    use crate::engine::{Engine, Event, Params};
    use crate::evidence::SpeechEvidence;
    use crate::fusion::{Fuser, Method};
    use crate::gesture::import::read_skeleton;
    use crate::speech::{Backend, SpeechChannel};
    use crate::tui::app::tests::gesture;
    use crate::tui::app::{App, ChannelHints};
    use crate::tui::draw::draw;
    use crate::tui::msg::{ChannelUpdate, Snapshot, Update};

    const PICTURE: &str = "docs/screen.svg";
    const WIDTH: u16 = 120;
    const HEIGHT: u16 = 40;

    /// The screen after 150 episodes of a session with advice by key, by a recording and by a
    /// gesture, paused: what a trainer sees a few minutes into the first lesson.
    fn lesson() -> Buffer {
        let mut engine = Engine::new(0, Params::default()).unwrap();
        let mut app = App::new(
            Some("sessions/train-0.journal.jsonl".into()),
            Fuser::new(Method::Model),
            ChannelHints::default(),
        );
        for e in [
            Event::RunEpisodes { count: 150 },
            Event::Advise {
                advice: Advice::keystroke(Label::GET),
                evidence: None,
            },
        ] {
            let records = engine.apply(e);
            app.update(Update::Records(records));
        }
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        // A gesture file playing: a frame of its stroke and the window's output then.
        let file = root.join("recordings/gestures/test/get-5.csv");
        let rec = read_skeleton(&file).unwrap();
        let frame = rec.frames[rec.frames.len() / 2];
        app.update(Update::Channel(ChannelUpdate::GestureFrame(frame)));
        let ChannelUpdate::GestureLive { output, .. } = gesture(Label::GET, 0.8) else {
            unreachable!()
        };
        let file = "get-5.csv".into();
        app.update(Update::Channel(ChannelUpdate::GestureLive {
            file,
            output,
            stream: None,
        }));
        // A bundled recording said (`w`), through the replayed PocketSphinx N-best.
        let mut channel = SpeechChannel::new(Backend::Replay).unwrap();
        let r = channel
            .recognize_wav(&root.join("recordings/speech/festival-slt/get-2.wav"))
            .unwrap();
        let matches = channel.take_matches();
        let evidence = Box::new(SpeechEvidence::from(&r).with_matches(matches.clone()));
        app.update(Update::Channel(ChannelUpdate::Speech { evidence, matches }));
        let mut snap = Snapshot::of(&engine);
        snap.paused = true;
        app.update(Update::Snapshot(Box::new(snap)));
        let mut t = Terminal::new(TestBackend::new(WIDTH, HEIGHT)).unwrap();
        t.draw(|f| draw(f, &app)).unwrap();
        t.backend().buffer().clone()
    }

    /// A terminal colour as the picture paints it (`Reset`: the terminal's own).
    fn rgb(c: Color, default: &'static str) -> String {
        let named = match c {
            Color::Reset => default,
            Color::Black => "#1c1c1c",
            Color::Red => "#cc4444",
            Color::Green => "#55aa55",
            Color::Yellow => "#d7af00",
            Color::Blue => "#5f87d7",
            Color::Magenta => "#af5faf",
            Color::Cyan => "#3fa9b5",
            Color::Gray => "#bcbcbc",
            Color::DarkGray => "#767676",
            Color::LightRed => "#ff6f6f",
            Color::LightGreen => "#87d787",
            Color::LightYellow => "#ffd75f",
            Color::LightBlue => "#87afff",
            Color::LightMagenta => "#d787d7",
            Color::LightCyan => "#87d7d7",
            Color::White => "#eeeeee",
            Color::Rgb(r, g, b) => return format!("#{r:02x}{g:02x}{b:02x}"),
            Color::Indexed(i) => return format!("#{i:02x}{i:02x}{i:02x}"),
        };
        named.to_string()
    }

    fn escape(s: &str) -> String {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    }

    /// The buffer as SVG: a rectangle for every background other than the terminal's, and a
    /// line of text a row, a span for each run of cells of one style.
    fn svg(buf: &Buffer) -> String {
        const CW: f64 = 8.4;
        const CH: f64 = 17.0;
        const BG: &str = "#1e1e1e";
        const FG: &str = "#d0d0d0";
        let (w, h) = (buf.area.width, buf.area.height);
        let mut out = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0}\" height=\"{:.0}\" \
             font-family=\"DejaVu Sans Mono, monospace\" font-size=\"14\">\n\
             <rect width=\"100%\" height=\"100%\" fill=\"{BG}\"/>\n",
            f64::from(w) * CW,
            f64::from(h) * CH
        );
        for y in 0..h {
            for x in 0..w {
                let bg = buf[(x, y)].bg;
                if bg != Color::Reset {
                    let _ = writeln!(
                        out,
                        "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{CW}\" height=\"{CH}\" fill=\"{}\"/>",
                        f64::from(x) * CW,
                        f64::from(y) * CH,
                        rgb(bg, BG)
                    );
                }
            }
        }
        for y in 0..h {
            let _ = write!(
                out,
                "<text y=\"{:.1}\" xml:space=\"preserve\">",
                f64::from(y) * CH + 13.0
            );
            let mut x = 0;
            while x < w {
                let cell = &buf[(x, y)];
                let (fg, bold) = (cell.fg, cell.modifier.contains(Modifier::BOLD));
                let start = x;
                let mut text = String::new();
                while x < w
                    && buf[(x, y)].fg == fg
                    && buf[(x, y)].modifier.contains(Modifier::BOLD) == bold
                {
                    text.push_str(buf[(x, y)].symbol());
                    x += 1;
                }
                if text.trim().is_empty() {
                    continue;
                }
                let _ = write!(
                    out,
                    "<tspan x=\"{:.1}\" fill=\"{}\"{}>{}</tspan>",
                    f64::from(start) * CW,
                    rgb(fg, FG),
                    if bold { " font-weight=\"bold\"" } else { "" },
                    escape(&text)
                );
            }
            out.push_str("</text>\n");
        }
        out.push_str("</svg>\n");
        out
    }

    fn picture() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(PICTURE)
    }

    #[test]
    fn the_readmes_picture_of_the_screen_is_the_programs() {
        let drawn = svg(&lesson());
        assert!(drawn.contains("next action:"), "{drawn}");
        let committed = std::fs::read_to_string(picture()).unwrap_or_default();
        assert!(
            committed == drawn,
            "{PICTURE} is not the screen the program draws: run scripts/make-screen-picture"
        );
    }

    /// Writes docs/screen.svg (scripts/make-screen-picture runs it).
    #[test]
    #[ignore]
    fn draw_the_readmes_picture_of_the_screen() {
        crate::io::write_atomic(&picture(), svg(&lesson()).as_bytes()).unwrap();
    }
}
