//! The tty top line: how one step's messages become lines (`docs/minihack-game.md`, "Message
//! lines").

/// Width rule of the 80-column tty: a message joins the current line when
/// `len(new) + len(line) + 3 < 72`.
const JOIN_LIMIT: usize = 72;

/// The message lines of one step. Buffers are reused between steps.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tty {
    lines: Vec<String>,
    used: usize,
    /// The current line is a prompt: the next message starts a new line.
    prompt_open: bool,
}

impl Tty {
    /// Starts a new step: no lines.
    pub(crate) fn clear(&mut self) {
        self.used = 0;
        self.prompt_open = false;
    }

    fn new_line(&mut self) -> &mut String {
        if self.used == self.lines.len() {
            self.lines.push(String::with_capacity(80));
        }
        let line = &mut self.lines[self.used];
        line.clear();
        self.used += 1;
        line
    }

    /// `pline`: appends a message, joining the current line when it fits.
    pub(crate) fn put(&mut self, msg: &str) {
        let joins = self.used > 0
            && !self.prompt_open
            && !msg.starts_with("You die")
            && msg.len() + self.lines[self.used - 1].len() + 3 < JOIN_LIMIT;
        if joins {
            let line = &mut self.lines[self.used - 1];
            line.push_str("  ");
            line.push_str(msg);
        } else {
            self.new_line().push_str(msg);
        }
        self.prompt_open = false;
    }

    /// A prompt (yn or getobj): it always starts a line of its own.
    pub(crate) fn prompt(&mut self, text: &str) {
        self.new_line().push_str(text);
        self.prompt_open = true;
    }

    /// Appends the echoed answer key to the open prompt line.
    pub(crate) fn echo(&mut self, key: u8) {
        if self.used > 0 {
            self.lines[self.used - 1].push(char::from(key));
        }
        self.prompt_open = false;
    }

    /// The lines of this step.
    pub(crate) fn lines(&self) -> &[String] {
        &self.lines[..self.used]
    }

    /// The final line, or "" when the step printed nothing.
    pub(crate) fn last(&self) -> &str {
        self.lines().last().map_or("", String::as_str)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_messages_share_a_line_and_death_starts_a_new_one() {
        let mut tty = Tty::default();
        tty.put("The bolt of cold bounces!");
        tty.put("The bolt of cold hits you!");
        tty.put("You die...");
        assert_eq!(
            tty.lines(),
            [
                "The bolt of cold bounces!  The bolt of cold hits you!",
                "You die..."
            ]
        );
    }

    #[test]
    fn a_third_bounce_does_not_fit_on_the_line() {
        let mut tty = Tty::default();
        for _ in 0..3 {
            tty.put("The bolt of cold bounces!");
        }
        assert_eq!(tty.lines().len(), 2);
        assert_eq!(tty.last(), "The bolt of cold bounces!");
    }

    #[test]
    fn prompts_take_their_own_line_and_clear_resets() {
        let mut tty = Tty::default();
        tty.put("You have no ammunition readied.");
        tty.prompt("What do you want to throw? [ab or ?*] ");
        assert_eq!(tty.lines().len(), 2);
        tty.clear();
        assert_eq!(tty.last(), "");
    }
}
