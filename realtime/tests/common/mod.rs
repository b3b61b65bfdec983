//! What the real-time runner's test files share.

/// One real-time run at a time: two at once on two cores would each miss the other's deadlines.
pub fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    REAL_TIME.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}
