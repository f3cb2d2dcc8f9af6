;; Domain skeleton: the learned types, predicates and action schemas are filled in.
(define (domain {domain_name})
  (:requirements :strips :typing)
  (:types {types})
  (:predicates
{predicates})
{actions})
