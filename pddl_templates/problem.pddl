;; Problem skeleton: the perceived objects, initial state and goal are filled in.
(define (problem {problem_name})
  (:domain {domain_name})
  (:objects
{objects})
  (:init
{init})
  (:goal (and
{goal})))
