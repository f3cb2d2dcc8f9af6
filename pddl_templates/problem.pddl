;; Problem skeleton. The perceived objects, the initial state and the goal are
;; filled into the placeholders in braces; what is filled in is indented like the
;; placeholder. Keep the parentheses balanced.
(define (problem {problem_name})
  (:domain {domain_name})
  (:objects
    {objects})
  (:init
    {init})
  (:goal (and
    {goal})))
