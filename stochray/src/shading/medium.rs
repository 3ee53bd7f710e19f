//! The stack of media a ray is inside, for indices of refraction and extinction
//! (Rayshade pushes a medium when a ray enters a transparent surface and pops it
//! when the ray leaves). A fixed-size value type: rays never allocate.

const MAX_NESTING: usize = 8;

#[derive(Clone, Copy, Debug)]
struct Medium {
    index: f32,
    statten: f32,
}

/// Air (index 1, no attenuation) under at most eight nested bodies.
#[derive(Clone, Copy, Debug)]
pub struct MediumStack {
    media: [Medium; MAX_NESTING],
    len: u8,
    /// Index of refraction of the top medium (`atmosphere INDEX`; 1 for air).
    top_index: f32,
}

const AIR: Medium = Medium {
    index: 1.0,
    statten: 1.0,
};

impl Default for MediumStack {
    fn default() -> MediumStack {
        MediumStack {
            media: [AIR; MAX_NESTING],
            len: 0,
            top_index: AIR.index,
        }
    }
}

impl MediumStack {
    /// Only the top medium, of index `top_index` (Rayshade's `TopMedium`).
    pub fn with_top_index(top_index: f32) -> MediumStack {
        MediumStack {
            top_index,
            ..MediumStack::default()
        }
    }

    fn top(&self) -> Medium {
        if self.len == 0 {
            Medium {
                index: self.top_index,
                statten: AIR.statten,
            }
        } else {
            self.media[self.len as usize - 1]
        }
    }

    /// True in the top medium (the atmosphere), inside no body.
    pub fn in_top_medium(&self) -> bool {
        self.len == 0
    }

    /// Index of refraction of the medium the ray travels in.
    pub fn index(&self) -> f32 {
        self.top().index
    }

    /// Transmission per unit distance of the medium the ray travels in.
    pub fn statten(&self) -> f32 {
        self.top().statten
    }

    /// The index of the medium outside the current one (where a leaving ray goes).
    pub fn outer_index(&self) -> f32 {
        self.popped().index()
    }

    /// The stack after entering a body. Past the nesting limit the innermost
    /// entry is replaced, so the index is still the newest body's.
    pub fn pushed(&self, index: f32, statten: f32) -> MediumStack {
        let mut s = *self;
        let slot = (s.len as usize).min(MAX_NESTING - 1);
        s.media[slot] = Medium { index, statten };
        s.len = (slot + 1) as u8;
        s
    }

    /// The stack after leaving the current body (leaving air stays in air).
    pub fn popped(&self) -> MediumStack {
        let mut s = *self;
        s.len = s.len.saturating_sub(1);
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_and_pop_restore_indices() {
        let air = MediumStack::default();
        let glass = air.pushed(1.5, 0.9);
        let water_in_glass = glass.pushed(1.33, 1.0);
        assert_eq!(air.index(), 1.0);
        assert_eq!(glass.index(), 1.5);
        assert_eq!(glass.statten(), 0.9);
        assert_eq!(water_in_glass.outer_index(), 1.5);
        assert_eq!(water_in_glass.popped().popped().index(), 1.0);
        assert_eq!(air.popped().index(), 1.0, "leaving air stays in air");
    }

    #[test]
    fn the_top_medium_keeps_its_index() {
        let water_world = MediumStack::with_top_index(1.33);
        assert!(water_world.in_top_medium());
        assert_eq!(water_world.index(), 1.33);
        let glass = water_world.pushed(1.5, 1.0);
        assert!(!glass.in_top_medium());
        assert_eq!(glass.outer_index(), 1.33);
        assert_eq!(glass.popped().index(), 1.33);
    }

    #[test]
    fn deep_nesting_never_overflows() {
        let mut s = MediumStack::default();
        for i in 0..20 {
            s = s.pushed(1.0 + i as f32, 1.0);
        }
        assert_eq!(s.index(), 20.0);
    }
}
