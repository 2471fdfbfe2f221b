//! Freeing large values off the critical path: unmapping a results file
//! of 10⁸ bytes, or freeing a front of tens of thousands of rows (each a
//! few separate allocations), takes milliseconds that a command need not
//! wait for.

/// Drops `value` on a thread of its own and returns at once. If no thread
/// can be started, `value` is dropped here (the closure holding it is
/// dropped with the failed spawn). A process that exits meanwhile leaves
/// what is left to the operating system, which reclaims it anyway.
pub fn drop_in_background<T: Send + 'static>(value: T) {
    let _ = std::thread::Builder::new()
        .name("regenopt-drop".into())
        .spawn(move || drop(value));
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    /// Sends on drop: proves the value is dropped, and not on this thread.
    struct Witness(mpsc::Sender<std::thread::ThreadId>);

    impl Drop for Witness {
        fn drop(&mut self) {
            let _ = self.0.send(std::thread::current().id());
        }
    }

    #[test]
    fn the_value_is_dropped_on_another_thread() {
        let (tx, rx) = mpsc::channel();
        drop_in_background(Witness(tx));
        let dropped_on = rx
            .recv_timeout(std::time::Duration::from_secs(10))
            .expect("the value was dropped");
        assert_ne!(dropped_on, std::thread::current().id());
    }
}
