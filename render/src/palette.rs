//! The fixed palette every picture is drawn in: one byte a pixel, the same colours in every
//! frame, so a GIF needs no quantisation and consecutive frames differ only where
//! something moved.

/// A palette index.
pub type Colour = u8;

/// Background.
pub const WHITE: Colour = 0;
/// Text and box outlines.
pub const BLACK: Colour = 1;
/// Lane centres (types 1–3).
pub const LANE: Colour = 2;
/// White road lines (types 6–8).
pub const LINE_WHITE: Colour = 3;
/// Yellow road lines (types 9–13).
pub const LINE_YELLOW: Colour = 4;
/// Road edges (types 15–16).
pub const ROAD_EDGE: Colour = 5;
/// Crosswalks (type 18).
pub const CROSSWALK: Colour = 6;
/// Other vehicles.
pub const VEHICLE: Colour = 7;
/// Pedestrians.
pub const PEDESTRIAN: Colour = 8;
/// Cyclists.
pub const CYCLIST: Colour = 9;
/// Other and unset object types.
pub const OTHER: Colour = 10;
/// The logged SDC (the ghost) and its logged path.
pub const GHOST: Colour = 11;
/// Red, amber, green and unknown signal states.
pub const SIGNAL_RED: Colour = 12;
/// Amber (caution) signals.
pub const SIGNAL_AMBER: Colour = 13;
/// Green (go) signals.
pub const SIGNAL_GREEN: Colour = 14;
/// Signals of unknown state.
pub const SIGNAL_UNKNOWN: Colour = 15;
/// The object the SDC collides with, and the collision banner.
pub const COLLISION: Colour = 16;
/// The SDC's outline while off the road, and the off-road banner.
pub const OFFROAD: Colour = 17;
/// The generator's event actor (synthetic scenes with labels).
pub const EVENT: Colour = 18;
/// The footer's background.
pub const PANEL: Colour = 19;
/// Secondary text.
pub const GREY_TEXT: Colour = 20;
/// Stop lines, speed bumps and driveways.
pub const MINOR: Colour = 21;
/// The first of [`DRIVERS`] driver colours: panel `k` draws its SDC in `DRIVER_0 + k`.
pub const DRIVER_0: Colour = 22;
/// Distinct SDC colours for compared drivers (red, purple, teal, brown).
pub const DRIVERS: usize = 4;
/// GIF transparency: "unchanged since the previous frame".
pub const TRANSPARENT: Colour = 31;
/// Colours in the palette (a power of two, for the GIF colour table).
pub const SIZE: usize = 32;

/// The colour of compared driver `k` (cycling when there are more than [`DRIVERS`]).
pub fn driver(k: usize) -> Colour {
    DRIVER_0 + (k % DRIVERS) as Colour
}

/// RGB of every index, in order.
pub const RGB: [[u8; 3]; SIZE] = {
    let mut t = [[0u8; 3]; SIZE];
    t[WHITE as usize] = [255, 255, 255];
    t[BLACK as usize] = [0, 0, 0];
    t[LANE as usize] = [205, 205, 205];
    t[LINE_WHITE as usize] = [160, 160, 160];
    t[LINE_YELLOW as usize] = [225, 175, 0];
    t[ROAD_EDGE as usize] = [35, 35, 35];
    t[CROSSWALK as usize] = [120, 160, 210];
    t[VEHICLE as usize] = [0, 114, 178];
    t[PEDESTRIAN as usize] = [230, 159, 0];
    t[CYCLIST as usize] = [0, 158, 115];
    t[OTHER as usize] = [140, 140, 140];
    t[GHOST as usize] = [60, 170, 90];
    t[SIGNAL_RED as usize] = [220, 0, 0];
    t[SIGNAL_AMBER as usize] = [245, 185, 0];
    t[SIGNAL_GREEN as usize] = [0, 175, 0];
    t[SIGNAL_UNKNOWN as usize] = [120, 120, 120];
    t[COLLISION as usize] = [255, 0, 200];
    t[OFFROAD as usize] = [255, 120, 0];
    t[EVENT as usize] = [150, 0, 150];
    t[PANEL as usize] = [242, 242, 242];
    t[GREY_TEXT as usize] = [95, 95, 95];
    t[MINOR as usize] = [190, 175, 150];
    t[DRIVER_0 as usize] = [213, 30, 30];
    t[DRIVER_0 as usize + 1] = [110, 40, 180];
    t[DRIVER_0 as usize + 2] = [0, 140, 150];
    t[DRIVER_0 as usize + 3] = [150, 90, 20];
    t[TRANSPARENT as usize] = [255, 255, 255];
    t
};

/// The palette as the GIF colour table wants it (`r, g, b` per index).
pub fn gif_table() -> Vec<u8> {
    RGB.iter().flatten().copied().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_colours_are_distinct_and_inside_the_table() {
        let named = [
            WHITE,
            BLACK,
            LANE,
            LINE_WHITE,
            LINE_YELLOW,
            ROAD_EDGE,
            CROSSWALK,
            VEHICLE,
            PEDESTRIAN,
            CYCLIST,
            OTHER,
            GHOST,
            SIGNAL_RED,
            SIGNAL_AMBER,
            SIGNAL_GREEN,
            SIGNAL_UNKNOWN,
            COLLISION,
            OFFROAD,
            EVENT,
            PANEL,
            GREY_TEXT,
            MINOR,
        ];
        let mut all: Vec<Colour> = named.to_vec();
        all.extend((0..DRIVERS).map(driver));
        for (i, a) in all.iter().enumerate() {
            assert!((*a as usize) < SIZE && *a != TRANSPARENT);
            for b in &all[i + 1..] {
                assert_ne!(RGB[*a as usize], RGB[*b as usize], "{a} and {b}");
            }
        }
        assert_eq!(gif_table().len(), 3 * SIZE);
        assert_eq!(driver(DRIVERS), driver(0));
    }
}
