//! The player and the playability checks, on tables built with the encoder:
//! two gaits of different lengths and the transitions between them.

use spider_table::player::StaticTables;
use spider_table::{
    Decision, EncodeHeader, FrameRecord, JOINTS, PlayError, PlayableError, Player, Playing, Tables,
    ValueUnit, check_playable, check_transition, decode, encode_into, encoded_len, gait_id,
};

fn push(body_x: i32) -> FrameRecord {
    FrameRecord {
        stance_mask: 0b1111,
        phase: 5,
        swing_leg: 0,
        body_um: [body_x, 0, 0],
        yaw_urad: 0,
    }
}

fn carry(leg: u8) -> FrameRecord {
    FrameRecord {
        stance_mask: 0b1111 & !(1 << (leg - 1)),
        phase: 3,
        swing_leg: leg,
        body_um: [0; 3],
        yaw_urad: 0,
    }
}

/// A table named `name` whose frame k holds pulses `base + k` and the given
/// records; `units` for the unplayable cases.
fn table(name: &str, base: i32, records: &[FrameRecord], units: ValueUnit) -> Vec<u8> {
    let frames: Vec<[i32; JOINTS]> = (0..records.len())
        .map(|k| [base + k as i32; JOINTS])
        .collect();
    let h = EncodeHeader {
        gait_id: gait_id(name),
        name,
        units,
        frame_period_us: 1000 * (base as u32 / 100),
        stride_um: 0,
        turn_urad: 0,
        channels: core::array::from_fn(|j| j as u8),
    };
    let mut out = vec![0; encoded_len(frames.len(), true)];
    encode_into(&h, &frames, Some(records), &mut out).unwrap();
    out
}

struct Set {
    forward: Vec<u8>,
    left: Vec<u8>,
    forward_to_left: Vec<u8>,
    left_to_forward: Vec<u8>,
}

fn set() -> Set {
    let pwm = ValueUnit::PwmMicroseconds;
    Set {
        // Gait 0, forward: 3 frames; gait 1, left: 2 frames.
        forward: table("forward", 1000, &[carry(1), push(10), push(20)], pwm),
        left: table("left", 2000, &[carry(2), push(0)], pwm),
        forward_to_left: table("forward-to-left", 1500, &[carry(3), push(0)], pwm),
        left_to_forward: table("left-to-forward", 2500, &[push(0)], pwm),
    }
}

fn d(bytes: &[u8]) -> spider_table::TableView<'_> {
    decode(bytes).unwrap()
}

fn tables(s: &Set) -> StaticTables<'_, 2> {
    StaticTables::new(
        [Some(d(&s.forward)), Some(d(&s.left))],
        [
            [None, Some(d(&s.forward_to_left))],
            [Some(d(&s.left_to_forward)), None],
        ],
    )
}

/// Plays `n` frames, deciding with `decide`; returns (table, frame, first
/// pulse) per frame and the gaits asked about.
fn play(
    player: &mut Player,
    t: &StaticTables<'_, 2>,
    n: usize,
    mut decide: impl FnMut(usize, usize) -> Decision,
) -> (Vec<(Playing, usize, u16)>, Vec<usize>) {
    let mut out = Vec::new();
    let mut asked = Vec::new();
    for k in 0..n {
        let Some(step) = player
            .advance_with(t, |g| {
                asked.push(g);
                decide(k, g)
            })
            .unwrap()
        else {
            break;
        };
        let pulses = t.pulses_us(step.playing, step.frame).unwrap();
        out.push((step.playing, step.frame, pulses[0]));
    }
    (out, asked)
}

#[test]
fn a_gait_loops_and_a_decision_is_asked_only_at_its_cycle_end() {
    let s = set();
    let t = tables(&s);
    let mut p = Player::new(0);
    assert_eq!(p.decision_due(&t), Ok(None));
    assert_eq!(
        (p.playing(), p.frame(), p.is_stopped()),
        (Playing::Gait(0), None, false)
    );
    let (frames, asked) = play(&mut p, &t, 7, |_, _| Decision::Continue);
    let f = Playing::Gait(0);
    assert_eq!(
        frames,
        [
            (f, 0, 1000),
            (f, 1, 1001),
            (f, 2, 1002),
            (f, 0, 1000),
            (f, 1, 1001),
            (f, 2, 1002),
            (f, 0, 1000)
        ]
    );
    // Asked before frames 3 and 6: after each last frame.
    assert_eq!(asked, [0, 0]);
    assert_eq!(p.decision_due(&t), Ok(None));
    assert_eq!((p.frame(), p.is_stopped()), (Some(0), false));
    p.advance(&t, Decision::Continue).unwrap();
    p.advance(&t, Decision::Continue).unwrap();
    assert_eq!(p.frame(), Some(2));
    assert_eq!(p.decision_due(&t), Ok(Some(0)));
}

#[test]
fn a_switch_plays_the_transition_once_then_the_new_gait() {
    let s = set();
    let t = tables(&s);
    let mut p = Player::new(0);
    // Ask to switch at every decision: only cycle ends count.
    let (frames, asked) = play(&mut p, &t, 9, |_, g| Decision::SwitchTo(1 - g));
    let (f, l) = (Playing::Gait(0), Playing::Gait(1));
    let fl = Playing::Transition { from: 0, to: 1 };
    let lf = Playing::Transition { from: 1, to: 0 };
    assert_eq!(
        frames,
        [
            (f, 0, 1000),
            (f, 1, 1001),
            (f, 2, 1002),
            (fl, 0, 1500),
            (fl, 1, 1501),
            (l, 0, 2000),
            (l, 1, 2001),
            (lf, 0, 2500),
            (f, 0, 1000)
        ]
    );
    assert_eq!(asked, [0, 1]);
    assert_eq!((p.gait(), p.playing(), p.frame()), (0, f, Some(0)));
}

#[test]
fn the_gait_changes_when_the_transition_starts_and_switching_to_itself_continues() {
    let s = set();
    let t = tables(&s);
    let mut p = Player::new(0);
    play(&mut p, &t, 3, |_, _| Decision::Continue);
    let step = p.advance(&t, Decision::SwitchTo(1)).unwrap().unwrap();
    assert_eq!(step.playing, Playing::Transition { from: 0, to: 1 });
    assert_eq!(p.gait(), 1);
    assert_eq!(step.period_us, 15_000);
    assert_eq!(step.record, carry(3));
    let mut q = Player::new(1);
    play(&mut q, &t, 2, |_, _| Decision::Continue);
    let step = q.advance(&t, Decision::SwitchTo(1)).unwrap().unwrap();
    assert_eq!((step.playing, step.frame), (Playing::Gait(1), 0));
}

#[test]
fn stop_ends_playback_for_good() {
    let s = set();
    let t = tables(&s);
    let mut p = Player::new(1);
    let (frames, _) = play(&mut p, &t, 10, |_, _| Decision::Stop);
    assert_eq!(frames.len(), 2);
    assert!(p.is_stopped());
    assert_eq!(p.advance(&t, Decision::Continue), Ok(None));
    assert_eq!(p.decision_due(&t), Ok(None));
}

#[test]
fn a_missing_table_is_an_error_that_changes_nothing() {
    let s = set();
    // No transition from left back to forward, and no gait 1 at all in the
    // second set.
    let t = StaticTables::new(
        [Some(d(&s.forward)), Some(d(&s.left))],
        [[None, Some(d(&s.forward_to_left))], [None, None]],
    );
    let mut p = Player::new(1);
    play(&mut p, &t, 2, |_, _| Decision::Continue);
    let before = p;
    assert_eq!(
        p.advance(&t, Decision::SwitchTo(0)),
        Err(PlayError::MissingTable(Playing::Transition {
            from: 1,
            to: 0
        }))
    );
    assert_eq!(p, before);
    let only_transition = StaticTables::new(
        [Some(d(&s.forward)), None],
        [[None, Some(d(&s.forward_to_left))], [None, None]],
    );
    let mut q = Player::new(0);
    play(&mut q, &only_transition, 3, |_, _| Decision::Continue);
    let before = q;
    assert_eq!(
        q.advance(&only_transition, Decision::SwitchTo(1)),
        Err(PlayError::MissingTable(Playing::Gait(1)))
    );
    assert_eq!(q, before);
    let mut r = Player::new(1);
    assert_eq!(
        r.advance(&only_transition, Decision::Continue),
        Err(PlayError::MissingTable(Playing::Gait(1)))
    );
    assert_eq!(
        PlayError::MissingTable(Playing::Transition { from: 1, to: 0 }).to_string(),
        "no transition table from gait 1 to gait 0"
    );
}

#[test]
fn playable_tables_and_the_reasons_others_are_not() {
    let s = set();
    assert_eq!(check_playable(&decode(&s.forward).unwrap(), 1), Ok(()));
    assert_eq!(
        check_transition(&decode(&s.forward_to_left).unwrap(), 259),
        Ok(())
    );
    let wrong = check_playable(&decode(&s.left).unwrap(), 1).unwrap_err();
    assert!(matches!(
        wrong,
        PlayableError::WrongGaitId {
            found: 3,
            expected: 1,
            ..
        }
    ));
    assert_eq!(
        wrong.to_string(),
        "its header says gait id 3 ('left'), this file name needs id 1"
    );
    let deg = table("forward", 1000, &[push(0)], ValueUnit::CentiDegrees);
    assert_eq!(
        check_playable(&decode(&deg).unwrap(), 1),
        Err(PlayableError::NotPulses {
            units: ValueUnit::CentiDegrees
        })
    );
    let up = table(
        "forward",
        1000,
        &[push(0), carry(4)],
        ValueUnit::PwmMicroseconds,
    );
    assert_eq!(
        check_playable(&decode(&up).unwrap(), 1),
        Err(PlayableError::LastFrameNotSafe)
    );
    // The forward table ends 20 µm on: fine for a gait, not for a transition.
    assert_eq!(
        check_transition(&decode(&s.forward).unwrap(), 1),
        Err(PlayableError::TransitionMovesBody { body_um: [20, 0] })
    );
    let mut v1 = vec![0; encoded_len(1, false)];
    let h = EncodeHeader {
        gait_id: 1,
        name: "forward",
        units: ValueUnit::PwmMicroseconds,
        frame_period_us: 1,
        stride_um: 0,
        turn_urad: 0,
        channels: core::array::from_fn(|j| j as u8),
    };
    encode_into(&h, &[[1500; JOINTS]], None, &mut v1).unwrap();
    assert_eq!(
        check_playable(&decode(&v1).unwrap(), 1),
        Err(PlayableError::NoRecords { version: 1 })
    );
}
